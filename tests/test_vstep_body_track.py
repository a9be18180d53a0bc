"""The bogie-frame part contacts in C (contact/body_track.c, vstep.c vs_body_track) against their numpy
reference (contact.body_track, Eq. B1, and VehicleModel._body_track_wrench): the law of one part on random
positions and velocities about the ground and both rail boxes, the frame wrench and its stage derivative on
random derailed states, and a derailed run segment with the frames on a rail head and on the ground, stepped
in the one compiled call, against the numpy backend."""
import ctypes

import numpy as np
import pytest

from vehicle_component import VehicleModel, load_vehicle_parameters, vkernel
from vehicle_component.contact.body_track import BodyPart, BodyTrackContact
from vehicle_testing import ETR500

H_G, K_G, C_G, MU_G, V_REG = 0.20, 1.0e7, 1.2e5, 0.4, 0.05
RAILS = [[0.7175, 0.7917], [-0.7917, -0.7175]]


def _lib():
    lib = vkernel.load()
    if lib is None:
        pytest.skip("DCW_COSIM_NO_VKERNEL asks for the numpy path")
    return lib


def test_sphere_law_matches_numpy_on_random_parts():
    """dcw_sphere_wrench against BodyTrackContact.wrench for 4000 parts about the ground and both rail boxes
    (centres outside, on the edge and inside the boxes, approaching and leaving)."""
    lib = _lib()
    rng = np.random.default_rng(18)
    n = 4000
    rad = rng.uniform(0.02, 0.2, n)
    pos = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1.0, 1.0, n), rng.uniform(-0.3, 0.25, n)])
    pos[:400, 1] = rng.choice([0.7175, 0.7917, -0.7917, -0.7175], 400)       # on a box edge
    pos[400:800, 2] = rng.choice([0.0, -H_G], 400)
    vel = rng.normal(0.0, 2.0, (n, 3))
    parts = [BodyPart(f"p{i}", 1, (0.0, 0.0, 0.0), float(r)) for i, r in enumerate(rad)]
    bt = BodyTrackContact(parts, RAILS, H_G, K_G, C_G, MU_G, V_REG, rail_stiffness_N_m=1.0e8,
                          rail_damping_N_s_m=2.5e5, rail_friction=0.4, ramp_m=0.002)
    F_ref, M_ref, ovl_ref = bt.wrench(pos, vel)
    prm = np.r_[bt.h_g, bt.k[0], bt.c[0], bt.mu[0], bt.k[1], bt.c[1], bt.mu[1], bt.v_reg, bt.ramp,
                bt.rails.reshape(-1)]
    F, M, ovl = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n)
    for i in range(n):
        p, v = np.ascontiguousarray(pos[i]), np.ascontiguousarray(vel[i])
        ovl[i] = lib.dcw_sphere_wrench(prm.ctypes.data, p.ctypes.data, v.ctypes.data, ctypes.c_double(rad[i]),
                                       F[i].ctypes.data, M[i].ctypes.data)
    assert (np.abs(F_ref).max(1) > 0).sum() > 1000 and (ovl_ref > 0).sum() > 200     # the law acts
    scale = np.abs(F_ref).max()
    assert np.abs(F - F_ref).max() <= 1e-9 * scale
    assert np.abs(M - M_ref).max() <= 1e-9 * scale
    assert np.abs(ovl - ovl_ref).max() <= 1e-12


def _frames_on_the_rails(m, rng=None):
    """m's nominal state with wheelset 1 sunk into the ballast and bogie 1 shifted onto the left rail head (2 mm
    overlap, as tests/test_contact_body_track.py); with rng, random offsets of both bogies and their rates."""
    m.initialize("nominal")
    y = m._y.copy()
    r, ang = y[0:21].reshape(7, 3), y[21:42].reshape(7, 3)
    v, w = y[42:63].reshape(7, 3), y[63:84].reshape(7, 3)
    r[3, 2] -= 0.30
    ang[3, 1] = 0.25
    r[1, 1] -= 0.25
    r[1, 2] -= 0.287
    if rng is not None:
        r[1] += (rng.normal(0.0, 0.05), rng.normal(0.0, 0.015), -rng.uniform(0.0, 0.03))   # on the rail head
        r[2, 1] -= rng.choice([0.0, 0.25])                   # the rear frame beside or over the rails,
        r[2, 2] -= rng.uniform(0.45, 0.6)                    # low: in the rail boxes or on the ground
        ang[1:3] += rng.normal(0.0, 0.03, (2, 3))
        v[1:3] += rng.normal(0.0, 1.0, (2, 3))
        w[1:3] += rng.normal(0.0, 1.0, (2, 3))
    m.set_state_vector(y)


@pytest.fixture(scope="module")
def pair():
    """A compiled and a numpy-backend model of the ETR 500."""
    c = VehicleModel(load_vehicle_parameters(ETR500))
    if c._kernel is None:
        pytest.skip("DCW_COSIM_NO_VKERNEL asks for the numpy path")
    return c, VehicleModel(load_vehicle_parameters(ETR500), backend="numpy")


def test_frame_wrench_and_derivative_match_numpy_on_random_derailed_states(pair):
    m, _ = pair
    rng = np.random.default_rng(7)
    acting = 0
    for _ in range(40):
        _frames_on_the_rails(m, rng)
        y = m._y
        m._bt_overlap_m = 0.0
        f_ref, t_ref, _ = m._body_track_wrench(y)
        ovl_ref, m._bt_overlap_m = m._bt_overlap_m, 0.0
        f, t = m._kernel.body_track(m, y, m._ref_s)
        scale = max(np.abs(f_ref).max(), 1.0)
        assert np.abs(f - f_ref).max() <= 1e-9 * scale
        assert np.abs(t - t_ref).max() <= 1e-9 * max(np.abs(t_ref).max(), 1.0)
        assert m._bt_overlap_m == pytest.approx(ovl_ref, abs=1e-12)
        k0 = np.linspace(-1.0, 1.0, 84)
        ka, kb = k0.copy(), k0.copy()
        m._body_track_add_derivative(y, ka)
        m._body_track_add_derivative_numpy(y, kb)
        assert np.abs(ka - kb).max() <= 1e-9 * max(np.abs(kb - k0).max(), 1.0)
        acting += (np.abs(f_ref[1:3]).max(1) > 1e3).sum()
    assert acting >= 40                                   # frames loaded in most of the 40 states x 2 frames


def test_derailed_segment_in_one_call_matches_the_numpy_backend(pair, monkeypatch):
    """40 internal steps with the front frame on the left rail head: every step in the one compiled call
    (parts included), the state within 1e-9 of the numpy backend's (the two differ only by rounding: the
    parts' law and frames are the same equations in a different order)."""
    from test_vstep import _count_calls
    m, ref = pair
    calls = _count_calls(monkeypatch)
    _frames_on_the_rails(m)
    _frames_on_the_rails(ref)
    assert np.array_equal(m._y, ref._y)
    f0 = m._body_track_wrench(m._y)[0]
    assert f0[1, 2] > 1e4                                  # the frame bears on the rail at the start
    for _ in range(10):
        m.step(4e-4)
        ref.step(4e-4)
        scale = np.maximum(np.abs(ref._y), 1.0)
        assert np.abs(m._y - ref._y).max() <= 1e-9 * scale.max()
        assert m.contact_diag[1] == pytest.approx(ref.contact_diag[1], rel=1e-9, abs=1e-12)
    assert calls == [(4, 4)] * 10                         # every internal step in the one call
    assert m.contact_diag[1] > 0.0                         # the rail overlap reached the diagnostics


def test_output_extras_match_numpy_on_random_states(pair):
    """vk_output_extras (bogie yaw relative to the carbody, overlap of rigid parts beyond their laws' travel)
    against the numpy formulas on states with the bogies displaced into their stops, some elements failed."""
    m, _ = pair
    rng = np.random.default_rng(3)
    over = 0
    for i in range(60):
        m.initialize("nominal")
        y = m._y.copy()
        y[0:21] += rng.normal(0.0, 0.04, 21)
        y[21:42] += rng.normal(0.0, 0.03, 21)
        m.set_state_vector(y)
        if i % 3 == 0:
            m.fail_element(str(rng.choice(m.elements.names)), 0.0)
        m.time_s = 0.1
        assert np.abs(m.bogie_yaw_rel_carbody_rad() - m.bogie_yaw_rel_carbody_rad_numpy()).max() <= 1e-12
        ref = m.max_overlap_frame_m_numpy()
        assert m.max_overlap_frame_m() == pytest.approx(ref, rel=1e-9, abs=1e-12)
        over += ref > 0.0
        m.elements.set_fail_times(np.full(m.elements.n, np.inf))
    assert over >= 20                                        # stops and faces overlapping in many states
