"""A rail that is absent under a wheelset (WheelRailContact.evaluate(k, rail_present), "Rail absent"):
the wheel over it has no running contact and no unresisted overlap, no wheel or axle part touches it, the
other rail's contacts are unchanged; both kernels agree; with both rails present nothing changes, bit for
bit; a wheelset whose rails are absent falls freely onto the sleepers of the track structure."""
import copy
import math

import numpy as np
import pytest

from vehicle_component.contact.ckernel import FIELDS, PARAM_NAMES
from vehicle_component.track_structure import TrackStructure, TrackStructureParameters, WheelGeometry
from vehicle_component.track_structure.wheel import WheelKinematics

from tests.contact_support import contact, kin
from tests.test_contact_kernel import random_states

COMBOS = [(True, True), (True, False), (False, True), (False, False)]


def _far_rails(c, present):
    """Independent reference of an absent rail for the rail-side and part contacts: a copy of the contact
    whose absent rails' heads are moved 100 m away, beyond the reach of every wheel and part."""
    r = copy.copy(c)
    far = np.array([100.0, -100.0])
    lo = np.where(present, c._rail_lo, far)
    hi = np.where(present, c._rail_hi, far)
    prm = c._prm.copy()
    prm[[PARAM_NAMES.index(k) for k in ("rlo0", "rlo1", "rhi0", "rhi1")]] = [lo[0], lo[1], hi[0], hi[1]]
    r._rail_lo, r._rail_hi, r._prm, r._prm_ptr = lo, hi, prm, prm.ctypes.data
    return r


@pytest.mark.parametrize("state", [False, True, "rolled"])
def test_kernel_matches_numpy_with_rails_absent(state):
    c = contact()
    if c.backend != "c":
        pytest.skip("no C compiler: only the numpy implementation is available")
    n = 3000
    k = random_states(np.random.default_rng(21), n, state)
    present = np.random.default_rng(22).random((n, 2)) > 0.4
    a, b = c.evaluate(k, present), c._evaluate_numpy(k, present)
    for name, _ in FIELDS:
        A, B = (np.asarray(getattr(r, name), dtype=float) for r in (a, b))
        assert np.abs(A - B).max() <= 1e-9 * (np.abs(B).max() + 1e-30), name
    assert np.array_equal(a.state, b.state) and np.array_equal(a.out_of_domain, b.out_of_domain)


@pytest.mark.parametrize("use_kernel", [True, False])
def test_both_rails_present_is_bit_identical_to_no_input(use_kernel):
    c = contact(use_kernel=use_kernel)
    for seed, state in ((31, False), (32, True), (33, "rolled")):
        k = random_states(np.random.default_rng(seed), 500, state)
        assert np.array_equal(c.evaluate(k)._buf, c.evaluate(k, np.ones((500, 2), dtype=bool))._buf)


@pytest.mark.parametrize("present", COMBOS)
@pytest.mark.parametrize("use_kernel", [True, False])
def test_absent_rail_carries_nothing_and_the_other_is_unchanged(present, use_kernel):
    c = contact(use_kernel=use_kernel)
    n = 2000
    rng = np.random.default_rng(41)
    k = random_states(rng, n, True)                 # derailed poses: rail sides and axle parts in play
    res = c.evaluate(k, np.tile(present, (n, 1)))
    full = c.evaluate(k)
    ref = _far_rails(c, np.array(present)).evaluate(k)
    for j in range(2):
        if present[j]:                               # its running contact as with both rails
            assert np.array_equal(res.normal_N[:, j], full.normal_N[:, j])
            assert np.array_equal(res.out_of_domain[:, j], full.out_of_domain[:, j])
        else:                                        # no running contact, no O1 from it, no domain flag
            assert not res.normal_N[:, j].any() and not res.out_of_domain[:, j].any()
            assert np.array_equal(res.wheel_force_N[:, j], res.side_force_N[:, j] + res.ground_force_N[:, j])
            assert (res.overlap_m[:, j] <= ref.overlap_m[:, j] + 1e-15).all()
    # rail-side and part contacts: as with the absent rail out of reach (the reference), to rounding
    for name in ("side_force_N", "ground_force_N", "part_force_N", "part_overlap_m"):
        A, B = np.asarray(getattr(res, name)), np.asarray(getattr(ref, name))
        assert np.abs(A - B).max() <= 1e-9 * (np.abs(B).max() + 1e-30), name
    if present == (False, False):
        assert not res.overlap_m.any() and not res.part_overlap_m.any()
    else:                                            # the sample reaches the present rail's contacts
        assert np.abs(res.side_force_N).max() > 0 and np.abs(res.part_force_N).max() > 0
    # the sample must show the absent rails mattered: the full contact has running forces and overlaps there
    absent = [j for j in range(2) if not present[j]]
    if absent:
        assert full.normal_N[:, absent].any() and full.overlap_m[:, absent].any()


def test_wheel_over_an_absent_rail_falls_freely_onto_the_sleeper():
    """A wheelset at rest on its rails (upright, centred, over a sleeper centre) whose rails are both absent
    falls freely: no force from the wheel-rail contact, z(t) = -g t²/2, until its lowest ring (the flange,
    radius r0 + 28 mm) touches the sleeper top at t* = sqrt(2 h / g), h = z_ref - (r0 + 0.028) - z_sleeper.
    With the rails present the same wheelset is carried by the running contact (the fall needs the input)."""
    c = contact()
    g, m, dt = 9.81, 1840.0, 2e-4              # ETR 500 wheelset mass (etr500.yaml), test step
    p = TrackStructureParameters()
    r0 = float(c.placement.nominal_rolling_radius_m)
    wheel = WheelGeometry(tread_radius_m=r0)
    ts = TrackStructure(p, wheel=wheel, x_range_m=(0.0, 30.0))
    x0 = ts.geometry.sleeper_x_m(10)
    h = c.z_ref_m - (r0 + wheel.flange_height_m) - ts.geometry.sleeper_top_z_m
    t_star = math.sqrt(2.0 * h / g)
    y_w = np.array([1.0, -1.0]) * c.placement.tape_y_m
    absent = np.zeros((1, 2), dtype=bool)
    z, vz, t, t_touch = 0.0, 0.0, 0.0, None

    def forces(z, vz):
        res = c.evaluate(kin(1, z=z, vz=vz), absent)
        pos = np.column_stack([np.full(2, x0), y_w, np.full(2, c.z_ref_m + z)])
        tr = ts.evaluate(WheelKinematics.upright(pos, [[0.0, 0.0, vz]] * 2, 0.0, [1.0, -1.0]))
        return res, float(tr.force_N[:, 2].sum())

    while t < 1.5 * t_star:
        res, f_struct = forces(z, vz)
        assert not res.force_N.any() and not res.overlap_m.any() and (res.state == -1).all()
        if f_struct > 0.0:
            t_touch = t
            break
        assert z == pytest.approx(-0.5 * g * t * t, abs=1e-9)   # free fall, exact for constant acceleration
        z, vz = z + vz * dt - 0.5 * g * dt * dt, vz - g * dt     # force-free step: exact
        t += dt
    assert t_touch is not None and abs(t_touch - t_star) <= dt + 1e-12
    # with both rails present the running contact carries the wheelset 1 mm below its nominal height
    carried = c.evaluate(kin(1, z=-1e-3))
    assert carried.force_N[0, 2] > m * g
