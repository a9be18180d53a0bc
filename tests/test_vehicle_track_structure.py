"""The vehicle on the track structure (vehicle_component/track_coupling.py, track.structure = 1).

References, each independent of the coupling's own arithmetic:
- off by default, and switching it on and off again gives a run bit-identical to never switching it;
- the 8 wheels the structure sees follow the wheelset bodies: centre r + R (0, ±Y_t, 0), velocity
  v + ω × arm, angular velocity R ω_body, from the global body states (on tangent track the track frame is
  the global frame); the wheelset wrench is the contact's plus each wheel's force and its moment about the
  wheelset centre (C1);
- on the derailed-start run of scenarios/derailed_tangent.yaml: the strikes lock to the sleeper grid —
  each first touch of a sleeper happens with the wheel nearer that sleeper than any other and not past its
  top face (the rim meets its edge or top), sleepers are struck in order, and the grid rate (k_last − k_first)/(t_last − t_first) equals
  v̄/p (the closed form of the sleeper-passing frequency) within 2 %; the change of the vehicle's linear
  momentum along the track equals the time integral of the external longitudinal forces (rails, sleepers,
  ballast, parts), within 2 % of the gross longitudinal impulse; the invariants hold;
- save_state / restore_state (the FMU state) repeats the run bit for bit, rails and impact memory included;
- Vehicle.fmu exposes track.structure and the new outputs and runs with it on.
"""
import numpy as np
import pytest

from vehicle_component.errors import ParameterError
from vehicle_component.rotations import rotation_matrices

from vehicle_testing import ETR500

pytest.importorskip("vehicle_component.contact")

from vehicle_component import VehicleModel, load_vehicle_parameters  # noqa: E402
from vehicle_component.track import TrackParameters  # noqa: E402


def tangent_model(structure=1, start_position=0.294):
    m = VehicleModel(load_vehicle_parameters(ETR500), track=TrackParameters(curve_radius_m=0.0, cant_m=0.0))
    m.set_parameter("model.start_position", start_position)
    if structure:
        m.set_parameter("track.structure", 1)
    return m


def test_structure_is_off_by_default_and_switching_back_is_bit_identical():
    a = VehicleModel(load_vehicle_parameters(ETR500))
    b = VehicleModel(load_vehicle_parameters(ETR500))
    names = {n: v for n, v, _, _ in a.parameter_list()}
    assert names["track.structure"] == 0.0 and names["track.sleeper.spacing"] == 0.60
    b.set_parameter("track.structure", 1)
    assert type(b.contact).__name__ == "TrackCoupling"
    b.set_parameter("track.structure", 0)
    assert type(b.contact).__name__ == "WheelRailContact"
    for m in (a, b):
        m.initialize("derailed", lateral_offset_m=0.75, yaw_rad=0.0, lateral_speed_m_s=0.4)
        m.step(0.02)
    assert np.array_equal(a._y, b._y)
    assert a.outputs()["track.sleeper_impacts"] == 0.0


def test_bad_structure_values_are_named():
    m = VehicleModel(load_vehicle_parameters(ETR500))
    with pytest.raises(ParameterError, match="track.structure"):
        m.set_parameter("track.structure", 2)
    with pytest.raises(ParameterError, match="spacing"):
        m.set_parameter("track.sleeper.top_width", 0.7)
    with pytest.raises(ParameterError, match="track.rail_lag_time"):
        m.set_parameter("track.rail_lag_time", -1.0)


def test_wheels_follow_the_wheelset_bodies_and_the_wrench_adds_up():
    m = tangent_model()
    m.initialize("derailed", lateral_offset_m=0.3, yaw_rad=0.01, lateral_speed_m_s=0.3)
    m.step(0.001)                           # still on the first sleeper
    c = m.contact
    kin, s = c._kinematics_now()
    wk, arm = c.wheel_kinematics(kin, s)
    r, ang, v, w = m._views(m._y)
    R = rotation_matrices(ang)
    for i in range(4):
        b = 3 + i
        wg = R[b] @ w[b]
        for side, sig in enumerate((1.0, -1.0)):
            j = 2 * i + side
            a = R[b] @ np.array([0.0, sig * c.tape_y_m, 0.0])
            np.testing.assert_allclose(wk.position_m[j], r[b] + a, atol=1e-9)
            np.testing.assert_allclose(wk.velocity_m_s[j], v[b] + np.cross(wg, a), atol=1e-9)
            np.testing.assert_allclose(wk.omega_rad_s[j], wg, atol=1e-9)
            assert wk.side[j] == sig
    # the wrench: contact alone + structure per wheel, moments carried to the wheelset centre
    m._stage_s = s
    total = c.evaluate(kin)
    m._stage_s = None
    res, tr, _ = c._stage
    inner = c._rail_contact(kin)
    F = np.asarray(inner.force_N) + tr.force_N.reshape(4, 2, 3).sum(axis=1)
    M = np.asarray(inner.moment_Nm) + (tr.moment_Nm + np.cross(arm, tr.force_N)).reshape(4, 2, 3).sum(axis=1)
    np.testing.assert_allclose(total.force_N, F, rtol=1e-12, atol=1e-6)
    np.testing.assert_allclose(total.moment_Nm, M, rtol=1e-12, atol=1e-6)
    assert tr.sleeper_normal_N[:4].sum() + tr.ballast_normal_N[:4].sum() > 0.0   # the derailed wheels


@pytest.fixture(scope="module")
def tangent_run():
    """0.4 s of scenarios/derailed_tangent.yaml (vehicle alone, built as Vehicle.fmu builds it), internal
    steps one by one: time, momentum along x, external x force, wheel x positions; outputs every 4 ms."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from derailed_tangent import scenario_model
    m, _dt = scenario_model()
    c = m.contact
    assert c.ts.backend in ("c", "numpy")

    def probe():
        """External x force on the vehicle and the wheels' x at the present state, without touching what the
        coupling keeps for its next step."""
        kept, acc = c._stage, c.inner._acc.copy()
        kin, s = c._kinematics_now()
        m._stage_s = s
        res = c.evaluate(kin)
        m._stage_s = None
        c._stage, c.inner._acc[:] = kept, acc
        f = float(np.asarray(res.force_N)[:, 0].sum())
        if m._body_track_engaged(None, m._y):
            f += float(m._body_track_wrench(m._y)[0][:, 0].sum())
        return f, c._wheel_xy(kin, s)[0]

    rows, wx, outs = [], [], []
    P = lambda: float((m.mass_kg * m._y[42:63].reshape(7, 3)[:, 0]).sum())
    for k in range(4001):
        if k:
            m.step(1e-4)
        f, x = probe()
        rows.append((m.time_s, P(), f))
        wx.append(x)
        if k % 40 == 39:
            outs.append(m.outputs())
    return m, np.array(rows), np.array(wx), outs


def _strikes_with_force(m, wheels=range(4)):
    """Per front wheel: the distinct sleepers struck with a force (first touch of each, in time order); a
    grazing touch whose normal force stays 0 (receding at first touch, Flores law clipped at 0) strikes nothing."""
    ts = m.contact.ts
    first = {w: {} for w in wheels}
    for r in ts.impacts + list(ts._open.values()):
        if r.wheel in first and r.peak_normal_N > 0.0:
            seen = first[r.wheel].get(r.sleeper, np.inf)
            first[r.wheel][r.sleeper] = min(seen, r.t_start_s)
    return {w: sorted(d.items(), key=lambda kv: kv[1]) for w, d in first.items()}


def test_sleeper_strikes_lock_to_the_sleeper_grid_at_v_over_p(tangent_run):
    m, rows, wx, _outs = tangent_run
    p = m.contact.option.params
    t = rows[:, 0]
    for wheel, seq in _strikes_with_force(m).items():
        assert len(seq) >= 10, f"wheel {wheel + 1}: {len(seq)} sleepers struck"
        ks = np.array([k for k, _ in seq])
        ts = np.array([tt for _, tt in seq])
        assert np.all(np.diff(ks) > 0), f"wheel {wheel + 1} strikes sleepers out of order: {ks}"
        x_touch = np.interp(ts, t, wx[:, wheel])
        x_k = p.sleeper_first_x_m + ks * p.sleeper_spacing_m
        ahead = x_k - x_touch               # the rim meets the sleeper's edge or top, never one behind the wheel
        assert np.all((ahead > -0.5 * p.sleeper_top_width_m) & (ahead < 0.5 * p.sleeper_spacing_m)), (wheel, ahead)
        i0, i1 = np.searchsorted(t, [ts[0], ts[-1]])
        v_bar = (wx[i1, wheel] - wx[i0, wheel]) / (t[i1] - t[i0])
        grid = (ks[-1] - ks[0]) / (ts[-1] - ts[0])
        assert grid == pytest.approx(v_bar / p.sleeper_spacing_m, rel=0.02), (wheel, grid, v_bar)


def test_speed_change_balances_the_integrated_longitudinal_forces(tangent_run):
    _m, rows, _wx, _outs = tangent_run
    t, P, F = rows.T
    impulse = np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(t))
    gross = np.sum(0.5 * (np.abs(F[1:]) + np.abs(F[:-1])) * np.diff(t))
    assert gross > 0.0
    assert P[-1] - P[0] == pytest.approx(impulse, abs=0.02 * gross), (P[-1] - P[0], impulse, gross)


def test_derailed_tangent_run_keeps_the_invariants(tangent_run):
    _m, _rows, _wx, outs = tangent_run
    assert max(o["diag.max_interpenetration_m"] for o in outs) <= 0.02
    assert sum(o["diag.contact_out_of_domain"] for o in outs) == 0
    codes = {int(o[f"wheel[{j}].state"]) for o in outs for j in range(1, 5)}
    assert codes <= {-1, 2, 4, 5, 6}, codes          # derailed front wheels: never on a rail in running place
    assert {int(o[f"wheel[{j}].state"]) for o in outs for j in range(5, 9)} <= {0, 1}


def test_save_and_restore_repeat_the_run_bit_for_bit():
    m = tangent_model()
    m.initialize("derailed", lateral_offset_m=0.3, yaw_rad=0.0, lateral_speed_m_s=0.5)
    m.step(0.01)
    st = m.save_state()
    m.step(0.02)
    y1, n1, lag1 = m._y.copy(), len(m.contact.ts.impacts), m.contact.lagged_load_N.copy()
    m.restore_state(st)
    m.step(0.02)
    assert np.array_equal(m._y, y1) and len(m.contact.ts.impacts) == n1
    assert np.array_equal(m.contact.lagged_load_N, lag1)


def test_vehicle_fmu_runs_on_the_track_structure(builtin_fmus):
    from fmpy import read_model_description, simulate_fmu
    md = read_model_description(str(builtin_fmus["vehicle"]))
    names = {v.name: v for v in md.modelVariables}
    for n in ("track.structure", "track.sleeper.spacing", "track.ballast.k_phi", "wheel[1].sleeper_Fz",
              "wheel[8].ballast_Fx", "wheelset1.rail_roll_left", "track.fastenings_failed",
              "track.sleeper_impacts", "track.last_impact_force", "track.speed_loss"):
        assert n in names, n
    assert names["wheel[1].sleeper_Fz"].unit == "N" and names["wheelset1.rail_roll_left"].unit == "rad"
    r = simulate_fmu(str(builtin_fmus["vehicle"]), stop_time=0.008, step_size=4e-4,
                     start_values={"track.structure": 1.0, "track.curve_radius_m": 0.0, "track.cant_m": 0.0,
                                   "model.start_position": 0.294, "initial.start": 2,
                                   "initial.lateral_offset": 0.3, "initial.yaw": 0.0, "initial.lateral_speed": 0.0},
                     output=["wheel[1].state", "wheel[1].sleeper_Fz", "wheel[5].state", "track.sleeper_impacts"])
    assert r["wheel[1].sleeper_Fz"][0] > 50e3                    # the derailed wheel rests on a sleeper
    assert set(r["wheel[1].state"]) <= {-1.0, 5.0} and set(r["wheel[5].state"]) == {0.0}
    assert r["track.sleeper_impacts"][-1] >= 4


def _sunk_front_wheelset():
    """The tangent model at equilibrium with wheelset 1 0.15 m below its nominal height (kinematics only)."""
    m = tangent_model()
    m.initialize("equilibrium")
    c = m.contact
    kin, s = c._kinematics_now()
    kin.z_m[0] -= 0.15
    x = np.repeat(np.asarray(s, dtype=float), 2)
    idx = np.tile([0, 1], 4)
    return c, kin, s, x, idx


def test_a_rail_that_comes_back_inside_a_wheelset_is_run_under():
    """R1 (TrackCoupling._run_under): wheelsets 1 and 2 come from a released span of the left rail onto
    an intact one. Wheelset 1 is 0.15 m below its nominal height (its wheels over the heads, treads 0.15 m
    into them: it dropped while the rail was absent), so that rail cannot stand there: its span fails
    (mode 4) and stays released. Wheelset 2 is at its nominal height: the rail comes back and guides."""
    c, kin, s, x, idx = _sunk_front_wheelset()
    prev = np.ones((4, 2), dtype=bool)
    prev[:2, 0] = False                                  # the left rail did not guide under wheelsets 1, 2
    c._set_rail_pose(np.zeros(8), np.zeros(8), np.zeros(8), prev.ravel())
    assert c.ts.rail_pose(x, idx)[3].all()               # intact where they are now
    pose = c._run_under(kin, c.ts.rail_pose(x, idx), x, idx)
    guides = pose[3].reshape(4, 2)
    assert not guides[0, 0] and guides[1, 0] and guides[:, 1].all() and guides[2:].all()
    left = c.ts.rails[0]
    e = int((s[0] - left.x_m[0]) // left.L_m)
    assert left.failed[[e, e + 1]].all() and (left.failure_mode[[e, e + 1]] == 4).all()
    assert left.failed.sum() == 2 and not c.ts.rails[1].failed.any()
    # with the rail kept absent the sunk wheelset's left wheel has no unresisted overlap
    c._set_rail_pose(*pose)
    assert c._rail_contact(kin).overlap_m[0, 0] == 0.0


def test_a_released_rail_on_its_seats_inside_a_sunk_wheelset_is_run_under():
    """R1 for a rail that stands only on its seats: wheelset 1's span of the left rail is released (lateral
    failure) but upright and seated, so present; wheelset 1 is 0.15 m low (its left wheel over the head, the
    tread 0.15 m into it), which that rail cannot resist: the span is marked run under (mode 4) and the rail
    is absent there; nothing else changes."""
    c, kin, s, x, idx = _sunk_front_wheelset()
    left = c.ts.rails[0]
    e = int((s[0] - left.x_m[0]) // left.L_m)
    left.failed[[e, e + 1]], left.failure_mode[[e, e + 1]] = True, 1
    assert c.ts.rail_pose(x, idx)[3].all() and not left.guides_at([s[0]])[0]   # released, present
    c._set_rail_pose(np.zeros(8), np.zeros(8), np.zeros(8), np.ones(8, dtype=bool))
    guides = c._run_under(kin, c.ts.rail_pose(x, idx), x, idx)[3].reshape(4, 2)
    assert not guides[0, 0] and guides[:, 1].all() and guides[1:].all()
    assert (left.failure_mode[[e, e + 1]] == 4).all() and left.failed.sum() == 2
