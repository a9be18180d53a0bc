"""Rails on discrete fastenings: deflection and roll against an independent dense solve written here, the
classical rollover criterion, and fastenings that stay failed.

The reference is a separate finite-element model of the same beam on discrete supports: a fine mesh
(12 elements per sleeper span, the load on a mesh node), all five fields per node (w, w', v, v', φ) in one
dense matrix, the whole rail solved by numpy, under its self-weight q = 60.21 kg/m x 9.81 m/s^2 (EN 13674-1)
as the consistent loads of a uniform load on every fine element, the rail continuing beyond both ends (the
half-span beyond the end fastening adds its own consistent loads there). The library meshes node-to-node
between fastenings, loads between nodes through shape functions plus the fixed-fixed particular solution,
and solves a window around the load with banded Cholesky.
"""
import dataclasses
import math

import numpy as np
import pytest

from vehicle_component.track_structure import RailBeam, RailLoads, TrackStructure, TrackStructureParameters

P = TrackStructureParameters()
Q_N_M = 60.21 * 9.81                 # 60E1 self-weight per length (EN 13674-1 linear mass), N/m
SPACING = P.sleeper_spacing_m
N_SLEEPERS = 41
X_NODES = 0.3 + SPACING * np.arange(N_SLEEPERS)


def _hermite_k(EI, h):
    c = EI / h ** 3
    return c * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                         [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])


def _weight_loads(n, h, stride, q=Q_N_M):
    """Consistent loads (on w, w' of every node; `stride` DOFs per node) of a uniform downward q on n - 1 fine
    elements of length h, plus half a sleeper span beyond each end (the rail continues there)."""
    f = np.zeros(stride * n)
    fe = -q * np.array([h / 2, h * h / 12, h / 2, -h * h / 12])
    for i in range(n - 1):
        f[[stride * i, stride * i + 1, stride * (i + 1), stride * (i + 1) + 1]] += fe
    f[0] -= q * SPACING / 2
    f[1] += q * SPACING ** 2 / 12
    f[stride * (n - 1)] -= q * SPACING / 2
    f[stride * (n - 1) + 1] -= q * SPACING ** 2 / 12
    return f


def _window_weight_N(rail, x_load):
    """Weight of the solved stretch: q times the tributary spans of the window's fastenings."""
    lo, hi = rail._window(RailLoads([x_load], 0.0, 0.0))
    return Q_N_M * SPACING * (hi - lo)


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
    f = _weight_loads(n, h, 5)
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
    # equilibrium of the whole rail: vertical (wheel load + self-weight), lateral, and moments about the base line
    weight_N = Q_N_M * SPACING * N_SLEEPERS                      # every fastening's tributary span
    assert rail.seat_load_N.sum() == pytest.approx(V + weight_N, rel=1e-4)   # the regularising 1 N/m springs carry the rest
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


@pytest.mark.parametrize("mass_kg_m", [0.0, 60.21])
@pytest.mark.parametrize("span_fraction", [0.0, 0.5])
def test_rollover_onset_at_classical_criterion_for_unclamped_rail(span_fraction, mass_kg_m):
    """No clips (toe load and clip stiffness 0): only the vertical load holds the rail upright, and it rolls
    about its base edge once L h_L > (V + W) b/2 (b = 150 mm foot, h = 172 - 14 = 158 mm load line, W the
    weight of the stretch that rolls with it, the solved window): for a weightless rail the classical
    L/V > (b/2)/h = 0.475."""
    p = dataclasses.replace(P, fastening_toe_load_N=0.0, fastening_clip_stiffness_N_m=0.0,
                            rail_mass_per_length_kg_m=mass_kg_m)
    x_load, V = X_NODES[20] + span_fraction * SPACING, 100.0e3
    W = _window_weight_N(RailBeam(p, X_NODES), x_load) * mass_kg_m / 60.21
    criterion = (1.0 + W / V) * (p.rail_foot_width_m / 2) / p.lateral_load_height_m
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
    weight_N = Q_N_M * SPACING * rail.x_m.size
    assert (rail.seat_load_N.sum() + rail.released_seat_N.sum()) == pytest.approx(50.0e3 + weight_N, rel=1e-4)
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


def dense_compression_only(p, x_load, V, sub=12, q=Q_N_M):
    """w at every fastening of a free rail on compression-only supports k_z (no clip, no toe load) under its
    self-weight q and a vertical load V: a fine-mesh dense model of its own, with its own lift-off iteration
    (Hetenyi's beam on a tensionless discrete foundation)."""
    h = SPACING / sub
    n = (N_SLEEPERS - 1) * sub + 1
    x = X_NODES[0] + h * np.arange(n)
    K = np.zeros((2 * n, 2 * n))
    ke = _hermite_k(p.rail_E_Pa * p.rail_Iy_m4, h)
    for i in range(n - 1):
        K[2 * i:2 * i + 4, 2 * i:2 * i + 4] += ke
    f = _weight_loads(n, h, 2, q)
    f[2 * int(round((x_load - x[0]) / h))] -= V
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
    """Every fastening failed: a vertical wheel load and the rail's weight are carried by the bare seats in
    compression only (the rail lifts beyond Hetenyi's first zero, about 3 pi / (4 beta) = 1.7 m, by a
    fraction of a millimetre, and its weight brings it back onto its seats further on), none by the
    fastenings."""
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
    # within 1 % of the peak deflection: the window's free ends (the rail beyond them neither lifted nor
    # bending) are where the lifted stretch's few micrometres differ from the whole rail's
    np.testing.assert_allclose(rail.w_m[lo:hi], w_ref[lo:hi], rtol=0.03, atol=0.01 * np.abs(w_ref).max())
    assert rail.released_seat_N.sum() == pytest.approx(V + Q_N_M * SPACING * N_SLEEPERS, rel=1e-4)
    assert np.all(rail.released_seat_N >= 0.0)
    assert np.all(~rail.lifted[:lo]) and np.all(~rail.lifted[hi:]) and 0.0 < rail.w_m.max() < 1e-3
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
@pytest.mark.parametrize("mass_kg_m", [0.0, 60.21])
def test_released_rail_rolls_over_at_classical_criterion(backend, mass_kg_m):
    """A released rail is held upright only by its seats: it rolls about the base edge once the moment about
    it, L h_L, exceeds what the seats' compression holds, (V + W) b/2, W the weight of the stretch that rolls
    with the section (the solved window; b = 150 mm, h_L = 158 mm): for a weightless rail the classical
    L/V > (b/2)/h_L = 0.475; with the foot friction (mu_seat = 1, above the criterion) holding."""
    p = dataclasses.replace(P, fastening_seat_friction=1.0, rail_mass_per_length_kg_m=mass_kg_m)
    x_load, V = X_NODES[20] + 0.3, 100.0e3
    W = _window_weight_N(_released(p), x_load) * mass_kg_m / 60.21
    criterion = (1.0 + W / V) * (p.rail_foot_width_m / 2) / p.lateral_load_height_m
    rolled = lambda r: abs(_released_response(p, r, x_load, backend).phi_rad[20]) > p.rail_tip_angle_rad
    assert _onset(rolled, 0.2, 0.9) == pytest.approx(criterion, rel=0.05)
    below = _released_response(p, 0.95 * criterion, x_load, backend)
    assert below.converged and not (below.slip_sign != 0).all()
    # moments about the base line: the seats' roll moments balance L h_L below the onset
    assert below.released_roll_moment_Nm.sum() == pytest.approx(0.95 * criterion * V * p.lateral_load_height_m,
                                                                rel=1e-3)
    assert np.all(np.abs(below.released_roll_moment_Nm) <= below.released_seat_N * p.rail_foot_width_m / 2 + 1e-6)


@pytest.mark.parametrize("backend", ["numpy", "c"])
@pytest.mark.parametrize("mass_kg_m", [0.0, 60.21])
def test_released_rail_slides_at_seat_friction(backend, mass_kg_m):
    """mu_seat = 0.3, below the rollover ratio: the released rail slides sideways once L > mu_seat (V + W),
    the friction of every seat of the solved stretch (W its weight)."""
    p = dataclasses.replace(P, fastening_seat_friction=0.3, rail_mass_per_length_kg_m=mass_kg_m)
    x_load, V = X_NODES[20], 100.0e3
    W = _window_weight_N(_released(p), x_load) * mass_kg_m / 60.21
    slides = lambda r: abs(_released_response(p, r, x_load, backend).v_m[20]) > 0.01
    assert _onset(slides, 0.1, 0.45) == pytest.approx(0.3 * (1.0 + W / V), rel=0.05)
    below = _released_response(p, 0.28, x_load, backend)
    assert below.converged and abs(below.v_m[20]) < 2e-3
    assert -below.released_friction_N.sum() == pytest.approx(0.28 * V, rel=1e-3)
    assert np.all(np.abs(below.released_friction_N) <= 0.3 * below.released_seat_N + 1e-6)


@pytest.mark.parametrize("backend", ["numpy", "c"])
@pytest.mark.parametrize("released", [False, True])
def test_rail_under_its_self_weight_alone_settles_uniformly(backend, released):
    """Self-weight only (q = 60.21 kg/m x 9.81 m/s^2), the rail continuing beyond its ends: every seat carries
    q p, the rail settles by q p / k_z, the seats sum to q times the rail's length (n fastenings' spans) and
    between two fastenings it sags as a fixed-fixed span, q x^2 (p - x)^2 / (24 EI), all within 1e-6;
    nothing lifts, rolls or slides. Solved (a zero load in the window) or untouched (no load at all)."""
    qp, kz, EI = Q_N_M * SPACING, P.fastening_kz_N_m, P.rail_E_Pa * P.rail_Iy_m4
    for loads in (RailLoads([X_NODES[20] + 0.1], 0.0, 0.0), RailLoads(np.zeros(0), 0.0, 0.0)):
        rail = _released(P, backend) if released else RailBeam(P, X_NODES, backend=backend)
        rail.solve(loads)
        seat = rail.released_seat_N if released else rail.seat_load_N
        np.testing.assert_allclose(seat, qp, rtol=1e-6)
        assert seat.sum() == pytest.approx(Q_N_M * SPACING * N_SLEEPERS, rel=1e-6)
        np.testing.assert_allclose(rail.w_m, -qp / kz, rtol=1e-6)
        if not released:
            np.testing.assert_allclose(rail.pad_force_N, P.fastening_toe_load_N + qp, rtol=1e-6)
        assert not rail.lifted.any() and not rail.failed[~rail.failed].any() and rail.converged
        x = X_NODES[20] + np.array([0.0, 0.15, 0.3])
        a = x - X_NODES[20]
        w, v, phi = rail.displacement_at(x)
        np.testing.assert_allclose(w, -qp / kz - Q_N_M * a ** 2 * (SPACING - a) ** 2 / (24 * EI), rtol=1e-6)
        assert np.all(np.abs(v) < 1e-12) and np.all(np.abs(phi) < 1e-12)


def _pose_after(loads_lat_N, loads_ver_N, mu=0.5):
    """A TrackStructure whose right rail is released over its whole length, after one rail solve."""
    ts = TrackStructure(dataclasses.replace(P, fastening_seat_friction=mu), x_range_m=(0.0, 30.0))
    rail = ts.rails[1]
    rail.failed[:] = True
    rail.failure_mode[:] = 1
    x_k = rail.x_m[20] + 0.3
    ts.update_rails([x_k], [1], [loads_lat_N], [loads_ver_N])
    return ts, rail, x_k


def test_released_rail_is_present_where_it_is_and_absent_when_rolled_slid_thrown_or_run_under():
    """rail_pose's presence flag for a released rail: present under a wheel that it carries, and present where
    it has lifted a little (its weight holds it near its seats; the pose carries the lift) or tilted below the
    tip angle; absent once it rolls over (L h_L above (V + W) b/2: no bounded roll), slides off its seats
    (L above mu_seat (V + W)), is thrown off them (an upward load beyond the weight W of the solved stretch)
    or has been run under (mode 4)."""
    V = 100e3
    ts, rail, x = _pose_after(-0.3 * V, V)
    assert ts.rail_pose([x], [1])[3][0] and not rail.guides_at([x])[0]
    W = _window_weight_N(rail, x)
    crit = (1.0 + W / V) * (P.rail_foot_width_m / 2) / P.lateral_load_height_m
    ts, rail, x = _pose_after(-1.05 * crit * V, V, mu=1.0)                     # rolls about its base edge
    roll = ts.rail_pose([x], [1])[2][0]
    assert abs(roll) > P.rail_tip_angle_rad and not ts.rail_pose([x], [1])[3][0]
    ts.commit_presence([x], [1])                                               # it lies on its side there
    ts.update_rails([x], [1], [0.0], [V])                                     # the solve alone would right it
    assert abs(ts.rail_pose([x], [1])[2][0]) < 0.01 and not ts.rail_pose([x], [1])[3][0]
    assert rail.gone.sum() == 1 and ts.rail_pose([x + 1.2], [1])[3][0]        # that span only
    ts, rail, x = _pose_after(-0.95 * crit * V, V, mu=1.0)                     # tilted, still on its seats
    assert ts.rail_pose([x], [1])[3][0]
    ts, rail, x = _pose_after(0.0, -0.5 * W)                                   # pulled up: its weight holds it
    lat, ver, roll, present = ts.rail_pose([x], [1])
    assert rail.lifted[20] and rail.lifted[21] and 0.0 < ver[0] < 1e-3 and present[0]
    ts, rail, x = _pose_after(0.0, -1.5 * W)                                   # thrown off its seats
    assert ts.rail_pose([x], [1])[1][0] > P.rail_height_m and not ts.rail_pose([x], [1])[3][0]
    ts, rail, x = _pose_after(-0.45 * V, V, mu=0.3)                           # slides off its seats
    assert abs(rail.v_m[20]) > rail.half_b and not ts.rail_pose([x], [1])[3][0]
    ts, rail, x = _pose_after(-0.1 * V, V)
    ts.update_rails([x, x + 3.0], [1, 1], [-10e3, -10e3], [V, V])             # a bogie's two wheels
    assert ts.rail_pose([x, x + 3.0], [1, 1])[3].all()
    rail.fail_span([x])                                                       # R1: a wheelset ran under it
    assert not ts.rail_pose([x], [1])[3][0] and ts.rail_pose([x + 3.0], [1])[3][0]
