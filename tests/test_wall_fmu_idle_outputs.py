"""Wall.fmu's outputs of a wall at rest are not filled again while nothing changes them (the forces, moments
and nodal fields follow WallModel.output_epoch): every output read through FMI equals what a WallModel driven
alongside with the same inputs computes afresh, through idle steps, an impact, the plate ringing after it,
and a restore to an idle state while the impact's values are still in the FMU's output buffer."""
import numpy as np

from orchestrator.fmi.fmu_adapter import FmuAdapter
from wall_component import WallConfig, WallModel

N_POINTS = 32
R_FACE_M = 5500.0 + 2.2 - 0.15          # the default wall's struck face about the curve centre (0, 5500)
H_S = 1e-3


def _expected(m: WallModel, p, v, active, names):
    """The FMU's outputs (by name) from the model's own properties, computed now."""
    gap, closing = m.clearance(p, v, active)
    F = m.mean_force_on_points_N
    val = {"impact_force": m.impact_force_N, "M_tot": m.M_tot_Nm, "M_star": m.M_star_N_m_per_m,
           "min_gap": gap, "max_closing_speed": closing}
    for i in range(N_POINTS):
        for c, axis in enumerate("xyz"):
            val[f"cp[{i + 1}].F{axis}"] = F[i, c]
        for key, arr in (("penetration", m.penetration_m), ("contact", m.contact), ("outside", m.outside_portion),
                         ("xw", m.xw_m), ("hw", m.hw_m)):
            val[f"cp[{i + 1}].{key}"] = float(arr[i])
    for k, x in enumerate(m.base_moment_Nm_per_m):
        val[f"base_moment[{k + 1}]"] = x
    for key, arr in (("w", m.node_w_m), ("F", m.node_F_N), ("thx", m.node_thx_rad), ("thy", m.node_thy_rad)):
        for k, x in enumerate(arr):
            val[f"node[{k + 1}].{key}"] = x
    return np.array([float(val[n]) for n in names])


def _wall_and_model(builtin_fmus):
    """Wall.fmu in initialization mode, its cp[1] input batch, its output names and batch, and a WallModel
    of the same (default) configuration with point 1 active, the only point the FMU is given."""
    w = FmuAdapter("w", builtin_fmus["wall"])
    w.instantiate()
    w.setup_experiment(0.0, 1.0)
    w.enter_initialization_mode()
    ins = w.batch([f"cp[1].{c}" for c in ("x", "y", "z", "vx", "vy", "vz")])
    names = [n for n, x in w.variables.items() if x.causality == "output"]
    active = np.zeros(N_POINTS, dtype=bool)
    active[0] = True
    return w, ins, names, w.real_batch(names), WallModel(WallConfig(), n_points=N_POINTS), active


def test_idle_outputs_follow_the_model_through_impact_and_restore(builtin_fmus):
    w, ins, names, outs, ref, active = _wall_and_model(builtin_fmus)
    try:
        pv = np.zeros((N_POINTS, 6))
        pv[0] = [0.0, 5500.0 - R_FACE_M + 0.3, 0.5, 80.0, 0.0, 0.0]   # 0.3 m short of the face, running along it
        ins.values[:] = pv[0]
        ins.set()
        w.exit_initialization_mode()
        t, rows = 0.0, []

        def step(n, vy):
            nonlocal t
            for _ in range(n):
                pv[0, 0] += 80.0 * H_S
                pv[0, 1] += vy * H_S
                pv[0, 4] = vy
                ins.values[:] = pv[0]
                ins.set()
                w.do_step(t, H_S)
                ref.set_points(pv[:, :3], pv[:, 3:], active)
                ref.step(H_S)
                t += H_S
                got = outs.get().copy()
                np.testing.assert_array_equal(got, _expected(ref, pv[:, :3], pv[:, 3:], active, names))
                rows.append(got)

        step(10, 0.0)                                     # idle: the wall at rest, nothing near
        state, ref_state, saved, t_saved = w.get_state(), ref.save_state(), pv.copy(), t
        step(30, -10.0)                                   # towards the wall: an impact at ~10 ms from here
        impact = np.array(rows[10:])[:, names.index("impact_force")]
        assert impact.max() > 0 and np.array(rows[-1])[names.index("node[100].w")] != 0.0
        w.set_state(state)
        ref.restore_state(ref_state)
        pv[:], t = saved, t_saved
        ins.values[:] = pv[0]
        ins.set()
        np.testing.assert_array_equal(outs.get(), _expected(ref, pv[:, :3], pv[:, 3:], active, names))
        step(5, 0.0)                                      # idle again after the restore
        assert np.abs(np.array(rows[-5:])[:, names.index("impact_force")]).max() == 0.0
        w.free_state(state)
    finally:
        w.terminate()
        w.free()


def test_outside_flag_clears_on_the_first_idle_step(builtin_fmus):
    """A point beyond the wall line above the wall's top (flagged outside, no force, the wall stays at rest),
    then back on the track side: the first idle step after it clears the flag in the FMU's outputs too."""
    w, ins, names, outs, ref, active = _wall_and_model(builtin_fmus)
    try:
        pv = np.zeros((N_POINTS, 6))
        w.exit_initialization_mode()
        flags = []
        for k, (dy, z) in enumerate([(0.3, 0.5)] * 3 + [(-0.05, 2.0)] * 3 + [(0.3, 0.5)] * 3):
            pv[0] = [80.0 * H_S * k, 5500.0 - R_FACE_M + dy, z, 80.0, 0.0, 0.0]
            ins.values[:] = pv[0]
            ins.set()
            w.do_step(k * H_S, H_S)
            ref.set_points(pv[:, :3], pv[:, 3:], active)
            ref.step(H_S)
            got = outs.get().copy()
            np.testing.assert_array_equal(got, _expected(ref, pv[:, :3], pv[:, 3:], active, names))
            flags.append(got[names.index("cp[1].outside")])
        assert flags == [0.0] * 3 + [1.0] * 3 + [0.0] * 3
    finally:
        w.terminate()
        w.free()
