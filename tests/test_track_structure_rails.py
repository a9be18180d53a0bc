"""Rails on discrete fastenings: deflection and roll against an independent dense solve written here, the
classical rollover criterion, and fastenings that stay failed.

The reference is a separate finite-element model of the same beam on discrete supports: a fine mesh
(12 elements per sleeper span, the load on a mesh node), all five fields per node (w, w', v, v', φ) in one
dense matrix, the whole rail with free ends, solved by numpy. The library meshes node-to-node between
fastenings, loads between nodes through shape functions plus the fixed-fixed particular solution, and
solves a window around the load with banded Cholesky.
"""
import dataclasses
import math

import numpy as np
import pytest

from vehicle_component.track_structure import RailBeam, RailLoads, TrackStructure, TrackStructureParameters

P = TrackStructureParameters()
SPACING = P.sleeper_spacing_m
N_SLEEPERS = 41
X_NODES = 0.3 + SPACING * np.arange(N_SLEEPERS)


def _hermite_k(EI, h):
    c = EI / h ** 3
    return c * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                         [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])


def dense_reference(p, x_load, lateral_N, vertical_N, offset_m, height_m, sub=12):
    """(w, v, φ) under the load from a dense fine-mesh model of the rail on its fastenings."""
    h = SPACING / sub
    x = X_NODES[0] + h * np.arange((N_SLEEPERS - 1) * sub + 1)
    n = x.size
    nd = 5 * n                                # per node: w, w', v, v', φ
    K = np.zeros((nd, nd))
    kw, kv = _hermite_k(p.rail_E_Pa * p.rail_Iy_m4, h), _hermite_k(p.rail_E_Pa * p.rail_Iz_m4, h)
    kt = p.rail_G_Pa * p.rail_J_m4 / h * np.array([[1.0, -1.0], [-1.0, 1.0]])
    for i in range(n - 1):
        a, b = 5 * i, 5 * (i + 1)
        for dofs, ke in (([a, a + 1, b, b + 1], kw), ([a + 2, a + 3, b + 2, b + 3], kv), ([a + 4, b + 4], kt)):
            K[np.ix_(dofs, dofs)] += ke
    hc = p.rail_centroid_height_m
    k_roll = p.pad_stiffness_N_m * p.rail_foot_width_m ** 2 / 12.0
    for i in range(0, n, sub):                # a fastening every `sub` nodes
        a = 5 * i
        K[a, a] += p.fastening_kz_N_m
        K[np.ix_([a + 2, a + 4], [a + 2, a + 4])] += p.fastening_ky_N_m * np.array([[1, hc], [hc, hc * hc]])
        K[a + 4, a + 4] += k_roll
    f = np.zeros(nd)
    js = []
    for xl, L, V, e, hl in zip(*(np.atleast_1d(a) for a in np.broadcast_arrays(x_load, lateral_N, vertical_N,
                                                                                  offset_m, height_m))):
        j = int(round((xl - x[0]) / h))
        assert abs(x[j] - xl) < 1e-9
        js.append(j)
        f[5 * j] += -V
        f[5 * j + 2] += L
        f[5 * j + 4] += -L * (hl - hc) - V * e
    u = np.linalg.solve(K, f)
    j = np.array(js)
    return u[5 * j], u[5 * j + 2], u[5 * j + 4]


@pytest.mark.parametrize("span_fraction", [0.0, 0.25, 0.5])
def test_deflection_and_roll_under_one_wheel_load_match_dense_solve(span_fraction):
    rail = RailBeam(P, X_NODES)
    x_load = X_NODES[20] + span_fraction * SPACING
    L, V, e, h = 20.0e3, 100.0e3, 0.01, P.lateral_load_height_m
    rail.solve(RailLoads([x_load], [L], [V], [e], [h]))
    assert not rail.lifted.any() and not (rail.yield_sign != 0).any() and not rail.failed.any()
    assert rail.converged
    w, v, phi = rail.displacement_at([x_load])
    w_ref, v_ref, phi_ref = (float(q[0]) for q in dense_reference(P, x_load, L, V, e, h))
    assert w[0] == pytest.approx(w_ref, rel=0.03)
    assert v[0] == pytest.approx(v_ref, rel=0.03)
    assert phi[0] == pytest.approx(phi_ref, rel=0.03)
    head = rail.head_lateral_m([x_load])[0]
    assert head == pytest.approx(v_ref - (h - P.rail_centroid_height_m) * phi_ref, rel=0.03)
    # equilibrium of the whole rail: vertical, lateral, and moments about the base line
    assert rail.seat_load_N.sum() == pytest.approx(V, rel=1e-4)   # the regularising 1 N/m springs carry the rest
    assert -rail.lateral_force_N.sum() == pytest.approx(L, rel=1e-4)   # the regularising 1 N/m springs carry the rest
    assert rail.roll_moment_Nm.sum() == pytest.approx(L * h + V * e, rel=1e-4)   # the regularising 1 N/m springs carry the rest


def test_two_wheels_in_one_span_and_a_bogie_superpose_like_the_dense_solve():
    """Loads in the same span (particular solutions add up) and a bogie's two wheels 3.0 m apart."""
    rail = RailBeam(P, X_NODES)
    x = np.array([X_NODES[15] + 0.15, X_NODES[15] + 0.45, X_NODES[20] + 0.3, X_NODES[25] + 0.3])
    L = np.array([10e3, -5e3, 15e3, 8e3])
    V = np.array([60e3, 40e3, 90e3, 80e3])
    e = np.array([0.0, 0.01, -0.01, 0.005])
    h = np.full(4, P.lateral_load_height_m)
    rail.solve(RailLoads(x, L, V, e, h))
    assert not rail.lifted.any() and not (rail.yield_sign != 0).any() and rail.converged
    w, v, phi = rail.displacement_at(x)
    w_ref, v_ref, phi_ref = dense_reference(P, x, L, V, e, h)
    np.testing.assert_allclose(w, w_ref, rtol=0.03)
    np.testing.assert_allclose(v, v_ref, rtol=0.03)
    np.testing.assert_allclose(phi, phi_ref, rtol=0.03)


def _rolls(params, lv_ratio, x_load, V=100.0e3):
    rail = RailBeam(params, X_NODES)
    rail.solve(RailLoads([x_load], [lv_ratio * V], [V], [0.0], [params.lateral_load_height_m]))
    return bool((rail.failure_mode == 3).any()), rail


@pytest.mark.parametrize("span_fraction", [0.0, 0.5])
def test_rollover_onset_at_classical_criterion_for_unclamped_rail(span_fraction):
    """No clips (toe load and clip stiffness 0): only the vertical wheel load holds the rail upright, and it
    rolls about its base edge once L/V > (b/2)/h (b = 150 mm foot, h = 172 - 14 = 158 mm load line): 0.475."""
    p = dataclasses.replace(P, fastening_toe_load_N=0.0, fastening_clip_stiffness_N_m=0.0)
    x_load = X_NODES[20] + span_fraction * SPACING
    criterion = (p.rail_foot_width_m / 2) / p.lateral_load_height_m
    lo, hi = 0.2, 1.0
    assert not _rolls(p, lo, x_load)[0] and _rolls(p, hi, x_load)[0]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _rolls(p, mid, x_load)[0] else (mid, hi)
    assert hi == pytest.approx(criterion, rel=0.05)
    rolled, rail = _rolls(p, 1.02 * hi, x_load)
    assert rolled and not (rail.failure_mode == 1).any()      # rolled over, not sheared off
    assert rail.converged
    assert not rail.guides_at([x_load])[0]


def test_clamped_rail_resists_beyond_the_unclamped_criterion():
    """With the clips' 20 kN toe load the same rail does not roll at the unclamped onset."""
    x_load = X_NODES[20]
    criterion = (P.rail_foot_width_m / 2) / P.lateral_load_height_m
    rolled, rail = _rolls(P, 1.1 * criterion, x_load)
    assert not rolled and not rail.failed.any()


def test_failed_fastening_carries_nothing_afterwards():
    ts = TrackStructure(P, x_range_m=(0.0, 30.0))
    rail = ts.rails[1]
    x_k = rail.x_m[20]
    ts.update_rails([x_k], [1], [-200.0e3], [100.0e3])            # 200 kN outwards on the right rail
    assert ts.fastenings_failed >= 1
    failed = rail.failed.copy()
    assert all(r == 1 for r, _, _ in ts.failed_fastenings())
    assert min(abs(x - x_k) for _, x, _ in ts.failed_fastenings()) < 1e-9
    # a small load afterwards: the failed fastenings stay failed and carry no force of any kind
    ts.update_rails([x_k], [1], [-5.0e3], [50.0e3])
    assert np.array_equal(rail.failed & failed, failed)
    for arr in (rail.seat_load_N, rail.lateral_force_N, rail.roll_moment_Nm):
        assert np.all(arr[failed] == 0.0)
    # the bare seats under the released rail carry what the intact fastenings do not (compression only)
    assert np.all(rail.released_seat_N[~failed] == 0.0) and np.all(rail.released_seat_N >= 0.0)
    assert (rail.seat_load_N.sum() + rail.released_seat_N.sum()) == pytest.approx(50.0e3, rel=1e-4)
    assert -(rail.lateral_force_N.sum() + rail.released_friction_N.sum()) == pytest.approx(-5.0e3, rel=1e-3)
    assert np.all(np.abs(rail.released_friction_N) <= P.fastening_seat_friction * rail.released_seat_N + 1e-6)
    # released but upright and on its seats, it is still there for the wheel (the seats carry it)
    lat, ver, roll, guides = ts.rail_pose([x_k, x_k + 5.0], [1, 1])
    assert not rail.guides_at([x_k])[0] and guides[0] and guides[1]
    # the left rail saw no load and nothing failed there
    assert not ts.rails[0].failed.any()


# ------------------------------------------------------------------ a released rail on its bare seats
def _released(params, backend="auto"):
    rail = RailBeam(params, X_NODES, backend=backend)
    rail.failed[:] = True
    rail.failure_mode[:] = 1
    return rail


def dense_compression_only(p, x_load, V, sub=12):
    """w at every fastening of a free rail on compression-only supports k_z (no clip, no toe load) under a
    vertical load V: a fine-mesh dense model of its own, with its own lift-off iteration (Hetenyi's beam on a
    tensionless discrete foundation)."""
    h = SPACING / sub
    n = (N_SLEEPERS - 1) * sub + 1
    x = X_NODES[0] + h * np.arange(n)
    K = np.zeros((2 * n, 2 * n))
    ke = _hermite_k(p.rail_E_Pa * p.rail_Iy_m4, h)
    for i in range(n - 1):
        K[2 * i:2 * i + 4, 2 * i:2 * i + 4] += ke
    f = np.zeros(2 * n)
    f[2 * int(round((x_load - x[0]) / h))] = -V
    sup = np.arange(0, n, sub)
    contact = np.ones(sup.size, dtype=bool)
    for _ in range(100):
        A = K.copy()
        A[2 * sup[contact], 2 * sup[contact]] += p.fastening_kz_N_m
        A[np.arange(0, 2 * n, 2), np.arange(0, 2 * n, 2)] += 1e-3          # the free parts stay solvable
        A[np.arange(1, 2 * n, 2), np.arange(1, 2 * n, 2)] += 1e-3
        w = np.linalg.solve(A, f)[2 * sup]
        new = w <= 0.0
        if np.array_equal(new, contact):
            return w, contact
        contact = new
    raise AssertionError("reference lift-off iteration did not settle")


@pytest.mark.parametrize("backend", ["numpy", "c"])
@pytest.mark.parametrize("span_fraction", [0.0, 0.5])
def test_released_rail_rests_on_compression_only_seats(span_fraction, backend):
    """Every fastening failed: a vertical wheel load is carried by the bare seats in compression only (the
    rail lifts freely beyond Hetenyi's first zero, about 3 pi / (4 beta) = 1.7 m), none by the fastenings."""
    rail = _released(P, backend)
    x_load, V = X_NODES[20] + span_fraction * SPACING, 100.0e3
    loads = RailLoads([x_load], [0.0], [V], [0.0], [P.lateral_load_height_m])
    rail.solve(loads)
    w_ref, contact = dense_compression_only(P, x_load, V)
    assert rail.converged and (~contact).any() and contact.sum() >= 3       # lift-off really is exercised
    lo, hi = rail._window(loads)                                          # the solved window around the load
    np.testing.assert_array_equal(~rail.lifted[lo:hi], contact[lo:hi])
    seat_ref = np.where(contact, -P.fastening_kz_N_m * w_ref, 0.0)
    np.testing.assert_allclose(rail.released_seat_N, seat_ref, atol=0.01 * V)
    np.testing.assert_allclose(rail.w_m[lo:hi], w_ref[lo:hi], rtol=0.03, atol=1e-6)
    assert rail.released_seat_N.sum() == pytest.approx(V, rel=1e-4) and np.all(rail.released_seat_N >= 0.0)
    for arr in (rail.seat_load_N, rail.pad_force_N, rail.lateral_force_N, rail.roll_moment_Nm):
        assert np.all(arr == 0.0)                  # the failed fastenings themselves carry nothing


def _released_response(params, lv_ratio, x_load, backend, V=100.0e3):
    rail = _released(params, backend)
    rail.solve(RailLoads([x_load], [lv_ratio * V], [V], [0.0], [params.lateral_load_height_m]))
    return rail


def _onset(pred, lo, hi):
    assert not pred(lo) and pred(hi)
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if pred(mid) else (mid, hi)
    return hi


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_released_rail_rolls_over_at_classical_criterion(backend):
    """A released rail is held upright only by its seats: it rolls about the base edge once L/V > (b/2)/h_L
    (b = 150 mm, h_L = 158 mm: 0.475), with the foot friction (mu_seat = 1, above the criterion) holding."""
    p = dataclasses.replace(P, fastening_seat_friction=1.0)
    x_load = X_NODES[20] + 0.3
    criterion = (p.rail_foot_width_m / 2) / p.lateral_load_height_m
    rolled = lambda r: abs(_released_response(p, r, x_load, backend).phi_rad[20]) > p.fastening_roll_failure_rad
    assert _onset(rolled, 0.2, 0.9) == pytest.approx(criterion, rel=0.05)
    below = _released_response(p, 0.95 * criterion, x_load, backend)
    assert below.converged and not (below.slip_sign != 0).all()
    # moments about the base line: the seats' roll moments balance L h_L below the onset
    assert below.released_roll_moment_Nm.sum() == pytest.approx(0.95 * criterion * 100.0e3 * p.lateral_load_height_m,
                                                                rel=1e-3)
    assert np.all(np.abs(below.released_roll_moment_Nm) <= below.released_seat_N * p.rail_foot_width_m / 2 + 1e-6)


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_released_rail_slides_at_seat_friction(backend):
    """mu_seat = 0.3, below the rollover ratio: the released rail slides sideways once L > mu_seat V."""
    p = dataclasses.replace(P, fastening_seat_friction=0.3)
    x_load = X_NODES[20]
    slides = lambda r: abs(_released_response(p, r, x_load, backend).v_m[20]) > 0.01
    assert _onset(slides, 0.1, 0.45) == pytest.approx(0.3, rel=0.05)
    below = _released_response(p, 0.28, x_load, backend)
    assert below.converged and abs(below.v_m[20]) < 2e-3
    assert -below.released_friction_N.sum() == pytest.approx(0.28 * 100.0e3, rel=1e-3)
    assert np.all(np.abs(below.released_friction_N) <= 0.3 * below.released_seat_N + 1e-6)


def _pose_after(loads_lat_N, loads_ver_N, mu=0.5):
    """A TrackStructure whose right rail is released over its whole length, after one rail solve."""
    ts = TrackStructure(dataclasses.replace(P, fastening_seat_friction=mu), x_range_m=(0.0, 30.0))
    rail = ts.rails[1]
    rail.failed[:] = True
    rail.failure_mode[:] = 1
    x_k = rail.x_m[20] + 0.3
    ts.update_rails([x_k], [1], [loads_lat_N], [loads_ver_N])
    return ts, rail, x_k


def test_released_rail_is_present_while_seated_and_absent_when_rolled_lifted_slid_or_run_under():
    """rail_pose's presence flag for a released rail: present under a wheel that it carries (upright, on its
    seats); absent once it rolls over (L/V above (b/2)/h_L), lifts off (an upward load), slides off its
    seats (L above mu_seat V) or has been run under (mode 4)."""
    crit = (P.rail_foot_width_m / 2) / P.lateral_load_height_m
    ts, rail, x = _pose_after(-0.3 * 100e3, 100e3)
    assert ts.rail_pose([x], [1])[3][0] and not rail.guides_at([x])[0]
    ts, rail, x = _pose_after(-1.05 * crit * 100e3, 100e3, mu=1.0)            # rolls about its base edge
    roll = ts.rail_pose([x], [1])[2][0]
    assert abs(roll) > P.fastening_roll_failure_rad and not ts.rail_pose([x], [1])[3][0]
    ts, rail, x = _pose_after(0.0, -10e3)                                      # pulled up: off both seats
    assert rail.lifted[20] and rail.lifted[21] and not ts.rail_pose([x], [1])[3][0]
    ts, rail, x = _pose_after(-0.45 * 100e3, 100e3, mu=0.3)                   # slides off its seats
    assert abs(rail.v_m[20]) > rail.half_b and not ts.rail_pose([x], [1])[3][0]
    ts, rail, x = _pose_after(-0.1 * 100e3, 100e3)
    ts.update_rails([x, x + 3.0], [1, 1], [-10e3, -10e3], [100e3, 100e3])     # a bogie's two wheels
    assert ts.rail_pose([x, x + 3.0], [1, 1])[3].all()
    rail.fail_span([x])                                                       # R1: a wheelset ran under it
    assert not ts.rail_pose([x], [1])[3][0] and ts.rail_pose([x + 3.0], [1])[3][0]
