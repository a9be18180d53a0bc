"""Wall.fmu: a thin pythonfmu slave over ``wall_component.WallModel`` (docs/interface.md, docs/model.md "Wall").

Variables (names of the interface contract, docs/interface.md):
- parameters: every ``WallConfig.parameter_specs()`` entry (``length``, ``height``, ..., ``friction`` and the
  numerical ones), fixed, with unit and description; ``cp[i].active`` (Integer, i = 1..N_POINTS, 32): -1 = auto
  (default: the point is active once the importer has set any of its inputs — an unconnected control point
  is inactive), 0 = never, 1 = always;
- inputs: ``cp[i].x/y/z`` (m), ``cp[i].vx/vy/vz`` (m/s), global frame;
- outputs: ``cp[i].Fx/Fy/Fz`` (N, force ON the vehicle, mean over the last communication step = impulse/h,
  so the impulse handed to the vehicle equals the wall's), ``impact_force`` (N, Σ normal forces now),
  ``M_tot`` (N.m, Eq. 13), ``M_star`` (N.m/m), ``base_moment[k]`` (N.m/m, base nodes k = 1..n_x+1 from
  x_w = 0), ``cp[i].penetration`` (m, Eq. 8), ``cp[i].contact`` (0/1), ``cp[i].outside`` (0/1, beyond the
  wall line off the modelled portion), ``cp[i].xw``, ``cp[i].hw`` (m, Eq. 6), ``node[k].w`` (m),
  ``node[k].thx`` / ``node[k].thy`` (rad, ∂w/∂y and −∂w/∂x), ``node[k].F`` (N, Eq. 10 nodal forces), nodes numbered as wall_component.mesh;
  ``min_gap`` (m) and ``max_closing_speed`` (m/s) of the active points against the struck face
  (``WallModel.clearance``; for ``master.adaptive``).

The model is (re)built from the parameters on entering initialization mode. ``canGetAndSetFMUstate``: the
state is ``WallModel.save_state()`` plus the inputs and their set-flags. The wall's messages (first impact,
points outside the modelled portion) go to the FMU logger. Output and input lists are moved vectorised
(``dcw_fmu_support.FastReals``); outputs are computed after a step only when read, by group (``LazyReals``),
the forces, moments and nodal fields only when the model's ``output_epoch`` changed since they were filled
(it stays while the wall is at rest with nothing near), and the rollback state holds the model state and the
inputs, no outputs.
"""
import math

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from dcw_fmu_support import FastReals, report_errors, add_int, add_real
from wall_component import WallConfig, WallModel

# Build-time parameter: the number of control points the FMU declares (cp[1..N_POINTS]); at least the
# vehicle's 32 (docs/interface.md). Change it here and rebuild (`cosim build`); a connection links the
# points both FMUs declare, unconnected points stay inactive.
N_POINTS = 32

# Declared ranges (FMI min/max, inclusive) of the parameters: the physical ranges WallConfig.validate
# enforces, so that a master or `cosim validate` refuses a thickness of -1 or E = 0 before the run. FMI has
# no strict bound: "> 0" is min = the smallest positive double, "< 0.5" is max = the double just below.
_POS = math.ulp(0.0)
RANGES = {
    "length": (_POS, None), "height": (_POS, None), "thickness": (_POS, None), "element_length": (_POS, None),
    "rows": (1, None), "E": (_POS, None), "nu": (0.0, math.nextafter(0.5, 0.0)), "rho": (_POS, None),
    "damping_ratio": (0.0, math.nextafter(1.0, 0.0)), "curve_radius": (_POS, None), "x_w0": (0.0, None),
    "H_c": (_POS, None), "restitution": (_POS, 1.0), "friction": (0.0, None), "damping_freq_low": (_POS, None),
    "damping_freq_high": (_POS, None), "internal_step": (_POS, None), "min_approach_speed": (_POS, None),
    "friction_slip_speed": (_POS, None), "contact_face": (0.0, 1.0), "cp[*].active": (-1, 1),
}


def _declare_range(var, lo, hi):
    """Write FMI ``min``/``max`` on a registered variable's type element (pythonfmu writes neither)."""
    to_xml = var.to_xml

    def with_range():
        node = to_xml()
        typed = node.find("Real") if node.find("Real") is not None else node.find("Integer")
        for attr, bound in (("min", lo), ("max", hi)):
            if bound is not None:
                typed.set(attr, repr(float(bound)) if typed.tag == "Real" else str(int(bound)))
        return node

    var.to_xml = with_range


class LazyReals(FastReals):
    """FastReals whose outputs are filled per group, only when a get asks for one of them after a step
    (``invalidate``); the rollback snapshot holds the inputs only (the outputs follow from the state)."""

    def lazy(self, groups, input_dependent=()):
        """groups: [(positions, fill function)] covering every output; ``input_dependent``: the groups that
        depend on the inputs too (stale again after a set)."""
        self._fills = [fill for _, fill in groups]
        self._on_input = list(input_dependent)
        self._group_of = np.zeros(len(self.out_names), dtype=np.intp)
        for g, (where, _) in enumerate(groups):
            self._group_of[where] = g
        self._stale = [True] * len(groups)

    def invalidate(self):
        self._stale = [True] * len(self._fills)

    def get(self, vrs):
        entry = self.read_entry(vrs)              # remembered for the lists read last (FastReals)
        _, pos, ok, need = entry
        if not ok:
            return None
        if need is None:                          # the groups the list falls in
            need = entry[3] = np.unique(self._group_of[pos]).tolist()
        stale = self._stale
        for g in need:
            if stale[g]:
                self._fills[g]()
                stale[g] = False
        return self.out[pos].tolist()

    def set(self, vrs, values):
        done = super().set(vrs, values)
        for g in self._on_input:
            self._stale[g] = True
        return done

    def snapshot(self):
        return {"inp": self.inp.copy(), "inp_set": self.inp_set.copy()}

    def restore(self, snap):
        self.inp[:] = snap["inp"]
        self.inp_set[:] = snap["inp_set"]
        self.invalidate()


def _mesh_counts(cfg):
    n_x = int(round(cfg.length_m / cfg.element_length_m))
    return (n_x + 1) * (int(cfg.rows) + 1), n_x + 1


class Wall(Fmi2Slave):
    author = "dcw-cosim"
    description = "Derailment containment wall: Kirchhoff-plate FEM with Lankarani-Nikravesh impact (paper Eqs. 4-13)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        defaults = WallConfig()
        self.params = {}
        self._specs = WallConfig.parameter_specs()
        for name, field, unit, desc in self._specs:
            value = getattr(defaults, field)
            self.params[name] = value
            getter = (lambda n=name: self.params[n])
            setter = (lambda v, n=name: self._set_param(n, v))
            if isinstance(value, int) and not isinstance(value, bool):
                add_int(self, name, "parameter", f"{desc} [{unit}]", getter, setter, variability="fixed")
            else:
                add_real(self, name, "parameter", None if unit == "1" else unit, desc, getter, setter,
                         variability="fixed")
            if name in RANGES:
                _declare_range(next(reversed(self.vars.values())), *RANGES[name])
        self.active_mode = [-1] * N_POINTS
        for i in range(N_POINTS):
            add_int(self, f"cp[{i + 1}].active", "parameter",
                    f"control point {i + 1}: -1 auto (active once its inputs are set), 0 inactive, 1 active",
                    getter=(lambda i=i: self.active_mode[i]), setter=(lambda v, i=i: self._set_active(i, v)),
                    variability="fixed")
            _declare_range(next(reversed(self.vars.values())), *RANGES["cp[*].active"])
        io = self.io = LazyReals()
        for i in range(1, N_POINTS + 1):
            for c in "xyz":
                io.input(self, f"cp[{i}].{c}", "m", f"{c} of control point {i}, global frame")
            for c in "xyz":
                io.input(self, f"cp[{i}].v{c}", "m/s", f"velocity {c} of control point {i}, global frame")
        self.n_nodes, self.n_base = _mesh_counts(defaults)
        self.sl_F = [io.output_family(self, "cp[{}].F" + c, N_POINTS, "N",
                                      "force ON the vehicle at control point {}, " + c + ", mean over the step")
                     for c in "xyz"]
        self.i_impact = io.output(self, "impact_force", "N", "sum of the normal impact forces now (Eq. 9)")
        self.i_mtot = io.output(self, "M_tot", "N.m", "integral of M_y along the wall base now (Eq. 13)")
        self.i_mstar = io.output(self, "M_star", "N.m/m", "largest |M_y| along the wall base now")
        self.sl_base = io.output_family(self, "base_moment[{}]", self.n_base, "N.m/m",
                                        "M_y at base node {} (x_w = (k-1) element lengths)")
        self.sl_pen = io.output_family(self, "cp[{}].penetration", N_POINTS, "m", "penetration of point {} (Eq. 8)")
        self.sl_contact = io.output_family(self, "cp[{}].contact", N_POINTS, None, "1 if point {} is in contact")
        self.sl_outside = io.output_family(self, "cp[{}].outside", N_POINTS, None,
                                           "1 if point {} is beyond the wall line off the modelled portion")
        self.sl_xw = io.output_family(self, "cp[{}].xw", N_POINTS, "m", "x_w of point {} on the wall (Eq. 6)")
        self.sl_hw = io.output_family(self, "cp[{}].hw", N_POINTS, "m", "height of point {} above the wall base (Eq. 6)")
        self.sl_w = io.output_family(self, "node[{}].w", self.n_nodes, "m", "out-of-plane deflection of node {}")
        self.sl_nF = io.output_family(self, "node[{}].F", self.n_nodes, "N", "impact force on node {} (Eq. 10)")
        self.sl_thx = io.output_family(self, "node[{}].thx", self.n_nodes, "rad", "rotation dw/dy of node {}")
        self.sl_thy = io.output_family(self, "node[{}].thy", self.n_nodes, "rad", "rotation -dw/dx of node {}")
        self.i_gap = io.output(self, "min_gap", "m", "smallest gap of an active control point to the struck face "
                               "(less a bound of the wall deflection; <= 0 in contact; 1e9 without points)")
        self.i_closing = io.output(self, "max_closing_speed", "m/s", "largest closing speed of an active control "
                                   "point towards the struck face (plus a bound of the wall's speed)")
        io.finalize(len(self.vars))
        io.lazy([(np.r_[self.sl_F[0], self.sl_F[1], self.sl_F[2], self.i_impact, self.sl_contact, self.sl_outside],
                  self._fill_forces),
                 (np.r_[self.i_mtot, self.i_mstar, self.sl_base], self._fill_moments),
                 (np.r_[self.sl_pen, self.sl_xw, self.sl_hw], self._fill_geometry),
                 (np.r_[self.sl_w, self.sl_nF, self.sl_thx, self.sl_thy], self._fill_nodes),
                 (np.r_[self.i_gap, self.i_closing], self._fill_clearance)], input_dependent=(4,))
        self._active_key = None
        self._active_mask = np.zeros(N_POINTS, dtype=bool)
        self.model = None
        self._dirty = True
        self._filled_at = [0, 0, 0]          # the model's output_epoch the forces / moments / nodes were filled at

    # -- parameters ---------------------------------------------------------------------------------
    def _set_param(self, name, value):
        self.params[name] = value
        self._dirty = True

    def _set_active(self, i, value):
        self.active_mode[i] = int(value)

    def _build(self):
        cfg = WallConfig.from_fmu_parameters(dict(self.params))
        self.model = WallModel(cfg, n_points=N_POINTS)
        self._filled_at = [0, 0, 0]
        n_nodes, n_base = _mesh_counts(cfg)
        if (n_nodes, n_base) != (self.n_nodes, self.n_base):
            self.log(f"the mesh has {n_nodes} nodes and {n_base} base nodes; this FMU declares node[k] and "
                     f"base_moment[k] for {self.n_nodes} / {self.n_base} (the default mesh): extra ones are not "
                     "exported, missing ones read 0", status=Fmi2Status.warning)
        self._dirty = False
        self._push_inputs()
        self._refresh()

    # -- helpers ------------------------------------------------------------------------------------
    def _active(self):
        """Active points (``cp[i].active``, or auto: any input set); recomputed only when either changes."""
        key = (int(self.io.inp_set.sum()), tuple(self.active_mode))
        if key != self._active_key:
            setf = self.io.inp_set.reshape(N_POINTS, 6).any(axis=1)
            mode = np.asarray(self.active_mode)
            self._active_mask = np.where(mode < 0, setf, mode > 0)
            self._active_key = key
        return self._active_mask

    def _push_inputs(self):
        a = self.io.inp.reshape(N_POINTS, 6)
        self.model.set_points(a[:, :3], a[:, 3:], self._active())

    def _refresh(self):
        """After a step: the outputs are filled when read (LazyReals); the model's messages go out now."""
        self.io.invalidate()
        for msg in self.model.pop_messages():
            self.log(msg, status=Fmi2Status.warning if "outside" in msg else Fmi2Status.ok)

    def _unchanged(self, group: int) -> bool:
        """Whether the outputs of group (0 forces, 1 moments, 2 nodes) in the buffer are those of the model
        now: filled at its present output_epoch (a step of the wall at rest with nothing near, after such a
        step, changes none of them); else marks them filled now."""
        epoch = self.model.output_epoch
        if self._filled_at[group] == epoch:
            return True
        self._filled_at[group] = epoch
        return False

    def _fill_forces(self):
        if self._unchanged(0):
            return
        m, o = self.model, self.io.out
        F = m.mean_force_on_points_N
        for c in range(3):
            o[self.sl_F[c]] = F[:, c]
        o[self.i_impact] = m.impact_force_N
        o[self.sl_contact] = m.contact
        o[self.sl_outside] = m.outside_portion

    def _fill_moments(self):
        if self._unchanged(1):
            return
        m, o = self.model, self.io.out
        o[self.i_mtot] = m.M_tot_Nm
        o[self.i_mstar] = m.M_star_N_m_per_m
        bm = np.asarray(m.base_moment_Nm_per_m)
        nb = min(bm.size, self.n_base)
        o[self.sl_base.start:self.sl_base.start + nb] = bm[:nb]

    def _fill_geometry(self):
        m, o = self.model, self.io.out
        o[self.sl_pen] = m.penetration_m
        o[self.sl_xw] = m.xw_m
        o[self.sl_hw] = m.hw_m

    def _fill_nodes(self):
        if self._unchanged(2):
            return
        m, o = self.model, self.io.out
        w, nF = np.asarray(m.node_w_m), np.asarray(m.node_F_N)
        nn = min(w.size, self.n_nodes)
        o[self.sl_w.start:self.sl_w.start + nn] = w[:nn]
        o[self.sl_nF.start:self.sl_nF.start + nn] = nF[:nn]
        o[self.sl_thx.start:self.sl_thx.start + nn] = np.asarray(m.node_thx_rad)[:nn]
        o[self.sl_thy.start:self.sl_thy.start + nn] = np.asarray(m.node_thy_rad)[:nn]

    def _fill_clearance(self):
        a = self.io.inp.reshape(N_POINTS, 6)
        gap, speed = self.model.clearance(a[:, :3], a[:, 3:], self._active())
        self.io.out[self.i_gap] = gap
        self.io.out[self.i_closing] = speed

    # -- FMI ----------------------------------------------------------------------------------------
    @report_errors
    def enter_initialization_mode(self):
        self._build()

    @report_errors
    def exit_initialization_mode(self):
        if self._dirty or self.model is None:
            self._build()
        self._push_inputs()
        self._refresh()

    def get_real(self, vrs):
        vals = self.io.get(vrs) if self.model is not None else None
        return vals if vals is not None else super().get_real(vrs)

    def set_real(self, vrs, values):
        if not self.io.set(vrs, values):
            super().set_real(vrs, values)

    @report_errors
    def do_step(self, current_time, step_size):
        self._push_inputs()
        self.model.step(step_size)
        self._refresh()
        return True

    def _get_fmu_state(self):
        return {"model": self.model.save_state(), "io": self.io.snapshot(), "active_mode": list(self.active_mode)}

    def _set_fmu_state(self, state):
        self.model.restore_state(state["model"])
        self.io.restore(state["io"])
        self.active_mode = list(state["active_mode"])
