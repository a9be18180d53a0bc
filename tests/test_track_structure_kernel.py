"""The compiled track-structure kernel (tkernel.c) equals the numpy implementation: every output of
`evaluate` over random derailed states (both wheel sides, roll, yaw, lateral and vertical speeds, on sleepers,
in cribs, on the shoulder and the slope), and the impact memory carried by `accept_step`."""
import numpy as np
import pytest

from vehicle_component.track_structure import TrackStructure, WheelKinematics, tkernel

pytestmark = pytest.mark.skipif(tkernel.load() is None, reason="no C compiler: the numpy backend is used")

FIELDS = ("force_N", "moment_Nm", "sleeper_force_N", "ballast_force_N", "sleeper_normal_N", "ballast_normal_N",
          "sinkage_m", "state")


def _random_wheels(seed, n=64):
    rng = np.random.default_rng(seed)
    ts = TrackStructure(x_range_m=(0.0, 60.0), backend="numpy")
    top = ts.geometry.sleeper_top_z_m
    pos = np.stack([rng.uniform(5, 50, n), rng.uniform(-2.4, 2.4, n), top + 0.55 + rng.uniform(-0.09, 0.03, n)], 1)
    vel = np.stack([rng.uniform(-5, 85, n), rng.uniform(-3, 3, n), rng.uniform(-1.5, 1.5, n)], 1)
    vel[: n // 8, 0] = rng.uniform(-0.04, 0.04, n // 8)           # some (nearly) at rest: rear arc loaded
    return WheelKinematics.upright(pos, vel, rng.uniform(0, 155, n), np.where(rng.uniform(size=n) > 0.5, 1.0, -1.0),
                                   roll_rad=rng.uniform(-0.3, 0.3, n), yaw_rad=rng.uniform(-0.2, 0.2, n))


def _close(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(np.max(np.abs(b)), 1.0)
    return np.max(np.abs(a - b)) <= 1e-9 * scale


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_compiled_kernel_equals_numpy(seed):
    kin = _random_wheels(seed)
    c = TrackStructure(x_range_m=(0.0, 60.0), backend="c")
    p = TrackStructure(x_range_m=(0.0, 60.0), backend="numpy")
    assert (c.backend, p.backend) == ("c", "numpy")
    for step in range(3):                                         # with and without impact memory
        rc, rp = c.evaluate(kin), p.evaluate(kin)
        assert np.count_nonzero(rp.sleeper_normal_N) > 5 and np.count_nonzero(rp.ballast_normal_N) > 5
        for f in FIELDS:
            assert _close(getattr(rc, f), getattr(rp, f)), (f, step)
        for key, val in rp.sleeper_contacts.items():
            assert _close(rc.sleeper_contacts[key], val), (key, step)
        c.accept_step(kin, rc, 1e-4 * step, 1e-4)
        p.accept_step(kin, rp, 1e-4 * step, 1e-4)
        kin.position_m[:, 2] -= 2e-4                               # deeper: contacts continue, δ̇⁻ kept
    assert len(c._open) == len(p._open) > 0


def test_backend_choice(monkeypatch):
    monkeypatch.setenv("DCW_COSIM_NO_CKERNEL", "1")
    assert TrackStructure(x_range_m=(0.0, 10.0)).backend == "numpy"
    with pytest.raises(RuntimeError, match="compiled kernel"):
        TrackStructure(x_range_m=(0.0, 10.0), backend="c")
    with pytest.raises(ValueError, match="backend"):
        TrackStructure(x_range_m=(0.0, 10.0), backend="fortran")


def test_compiled_rail_solve_equals_numpy_through_a_failure_cascade():
    """Four wheel loads on one rail, one pushing 150 kN outwards with 20 kN vertical: three solves in a row
    (fastenings fail and the load moves onto the neighbours) give the same rail and the same failures."""
    from vehicle_component.track_structure import RailBeam, RailLoads, TrackStructureParameters
    p = TrackStructureParameters()
    x_nodes = 0.3 + 0.6 * np.arange(100)
    loads = RailLoads([20.1, 23.1, 31.55, 34.55], [50e3, -20e3, 150e3, 10e3], [80e3, 90e3, 20e3, 70e3],
                      [0.0, 0.01, -0.02, 0.0], [p.lateral_load_height_m] * 4)
    c, n = RailBeam(p, x_nodes, backend="c"), RailBeam(p, x_nodes, backend="numpy")
    counts = []
    for _ in range(3):
        c.solve(loads)
        n.solve(loads)
        for f in ("w_m", "tw", "v_m", "tv", "phi_rad", "seat_load_N", "pad_force_N", "lateral_force_N",
                  "roll_moment_Nm", "released_seat_N", "released_friction_N", "released_roll_moment_Nm"):
            assert _close(getattr(c, f), getattr(n, f)), f
        for f in ("failed", "failure_mode", "lifted", "yield_sign", "slip_sign"):
            assert np.array_equal(getattr(c, f), getattr(n, f)), f
        assert c.converged == n.converged
        counts.append(int(c.failed.sum()))
    assert counts[0] > 0 and counts[-1] > counts[0]


def test_compiled_rail_pose_equals_numpy():
    from vehicle_component.track_structure import RailBeam, RailLoads, TrackStructureParameters
    p = TrackStructureParameters()
    x_nodes = 0.3 + 0.6 * np.arange(100)
    loads = RailLoads([20.1, 20.35, 31.55, 34.55], [30e3, -20e3, 60e3, 10e3], [80e3, 90e3, 40e3, 70e3],
                      [0.0, 0.01, -0.02, 0.0], [p.lateral_load_height_m] * 4)
    c, n = RailBeam(p, x_nodes, backend="c"), RailBeam(p, x_nodes, backend="numpy")
    c.solve(loads)
    n.solve(loads)
    xq = np.concatenate([loads.x_m, np.linspace(0.0, 60.0, 301)])
    for a, b in zip(c.displacement_at(xq), n.displacement_at(xq)):
        assert _close(a, b)
