"""The compiled right-hand side (vkernel.c) and whole RK4 steps (vstep.c) of the vehicle, through ctypes.

The numpy implementation (model.py, suspension.py, wheelset_track.py, track.py) is the reference; the C
files evaluate the same equations for speed (tests/test_vehicle_kernel.py, tests/test_vstep.py check the
agreement). The library is built at install (cbuild.py); env `DCW_COSIM_NO_VKERNEL=1` or
`VehicleModel(backend="numpy")` runs the numpy implementation instead.
"""
from __future__ import annotations

import ctypes

import numpy as np

from . import cbuild

D = ctypes.POINTER(ctypes.c_double)
I = ctypes.POINTER(ctypes.c_int)
VP = ctypes.c_void_p
NB = 7
_DECLARED = False

def load():
    """The compiled kernels' ctypes library with the vehicle functions declared, or None when env
    DCW_COSIM_NO_VKERNEL=1 asks for the numpy path; cbuild.CompiledKernelsError when it is not built."""
    if cbuild.numpy_requested("DCW_COSIM_NO_VKERNEL"):
        return None
    global _DECLARED
    lib = cbuild.load()
    if _DECLARED:
        return lib
    lib.vk_rhs.restype = None
    lib.vk_rhs.argtypes = [ctypes.c_double, VP, ctypes.c_double, VP, VP, ctypes.c_double, VP,
                           ctypes.c_int, VP, VP, VP, VP, VP, VP, VP, VP, VP, VP, VP, VP, VP, VP, VP, VP,
                           ctypes.c_int, VP, VP, VP, VP, VP, VP, VP,
                           ctypes.c_int, VP, VP, VP, ctypes.c_int,
                           ctypes.c_int, VP, VP, VP, VP]
    lib.vk_rhs_m.restype = None
    lib.vk_rhs_m.argtypes = [VP, ctypes.c_double, VP, ctypes.c_double, VP, VP, ctypes.c_int, ctypes.c_int,
                             VP, VP, VP, VP]
    lib.vk_track_update.restype = None
    lib.vk_track_update.argtypes = [VP, VP, VP, VP]
    lib.vk_axpy.restype = None
    lib.vk_axpy.argtypes = [VP, ctypes.c_double, VP, VP]
    lib.vk_rk4_combine.restype = None
    lib.vk_rk4_combine.argtypes = [VP, ctypes.c_double, VP, VP, VP, VP, VP]
    lib.vk_kinematics.restype = None
    lib.vk_kinematics.argtypes = [VP, VP, ctypes.c_double, VP, VP, VP]
    lib.vk_reference.restype = None
    lib.vk_reference.argtypes = [VP, VP, VP, VP, VP, VP, VP, ctypes.c_int, VP]
    lib.vk_project.restype = None
    lib.vk_project.argtypes = [VP, VP, VP, VP, VP, VP, VP, VP, ctypes.c_int]
    lib.vk_body_offsets.restype = None
    lib.vk_body_offsets.argtypes = [VP, VP, VP, ctypes.c_int, VP]
    lib.vs_steps.restype = ctypes.c_int
    lib.vs_steps.argtypes = [VP, VP, VP, ctypes.c_double, ctypes.c_double, ctypes.c_int, VP, VP, VP,
                             ctypes.c_double, VP, VP, ctypes.c_int, VP, VP]
    lib.vs_cp_kinematics.restype = None
    lib.vs_cp_kinematics.argtypes = [VP, VP, VP]
    lib.vk_output_extras.restype = None
    lib.vk_output_extras.argtypes = [VP, ctypes.c_double, VP, VP, ctypes.c_int, VP, VP, VP, VP]
    lib.vs_outputs.restype = ctypes.c_int
    lib.vs_outputs.argtypes = [VP, VP, ctypes.c_double, VP, VP, VP, VP, VP, ctypes.c_int, VP, VP, VP,
                               ctypes.c_double, VP, VP, ctypes.c_int, VP, VP]
    lib.vs_body_track.restype = None
    lib.vs_body_track.argtypes = [VP, VP, VP, VP, VP, VP, VP]
    lib.dcw_sphere_wrench.restype = ctypes.c_double
    lib.dcw_sphere_wrench.argtypes = [VP, VP, VP, ctypes.c_double, VP, VP]
    _DECLARED = True
    return lib


def _p(a):
    return a.ctypes.data


class _Model(ctypes.Structure):
    _fields_ = [("mass", VP), ("J", VP), ("gravity", ctypes.c_double), ("fixed", VP),
                ("E", ctypes.c_int), ("bi", VP), ("bj", VP), ("si", VP), ("sj", VP), ("kk", VP), ("cc", VP),
                ("pre", VP), ("gap", VP), ("kb", VP), ("d0", VP), ("krot", VP), ("crot", VP), ("has_rot", VP),
                ("uni", VP), ("unip", VP),
                ("nt", ctypes.c_int), ("te", VP), ("ta", VP), ("tkind", VP), ("toff", VP), ("tn", VP),
                ("tx", VP), ("tf", VP), ("ncp", ctypes.c_int), ("cpb", VP), ("cpl", VP),
                ("trk", VP), ("gpsi", VP), ("gx", VP), ("gy", VP), ("gk", VP), ("gdk", VP)]


class _StepContext(ctypes.Structure):
    """vs_ctx of vstep.c."""
    _fields_ = [("use_contact", ctypes.c_int), ("r0h", ctypes.c_double), ("prm", VP), ("tab", VP),
                ("n_u", ctypes.c_int), ("n_phi", ctypes.c_int), ("acc", VP), ("cout", VP), ("bt", ctypes.c_int),
                ("bt_gate", ctypes.c_double), ("bt_limit", ctypes.c_double), ("bt_n", ctypes.c_int * 2),
                ("bt_c", VP), ("bt_r", ctypes.c_double * 2), ("ncp", ctypes.c_int), ("cpb", VP), ("cpl", VP),
                ("bt_rad", VP), ("bt_prm", VP), ("bt_ovl", VP)]


class VehicleKernel:
    """Constant arrays of one model for the compiled functions (rebuilt whenever the model is rebuilt)."""

    def __init__(self, lib, model):
        self.lib = lib
        el = model.elements
        self.mass = np.ascontiguousarray(model.mass_kg, dtype=float)
        self.J = np.ascontiguousarray(model.inertia_kg_m2, dtype=float).reshape(-1)
        self.fixed = np.ascontiguousarray(model._fixed, dtype=np.intc)
        self.E = el.n
        self.bi = np.ascontiguousarray(el.bi, dtype=np.intc)
        self.bj = np.ascontiguousarray(el.bj, dtype=np.intc)
        self.arr = {k: np.ascontiguousarray(getattr(el, k), dtype=float).reshape(-1)
                    for k in ("s_i", "s_j", "k", "c", "preload", "d0", "kb")}
        self.gap = np.ascontiguousarray(el.gap_f, dtype=float).reshape(-1)
        krot = np.zeros((el.n, 2))
        crot = np.zeros((el.n, 2))
        krot[el.rot] = el.rot_k
        crot[el.rot] = el.rot_c
        self.krot = krot.reshape(-1)
        self.crot = crot.reshape(-1)
        self.has_rot = np.zeros(el.n, dtype=np.intc)
        self.has_rot[el.rot] = 1
        self.uni = np.ascontiguousarray(el.uni_flag, dtype=np.intc)
        self.unip = np.ascontiguousarray(el.uni_par, dtype=float).reshape(-1)
        te, ta, tk, toff, tn, xs, fs = [], [], [], [], [], [], []
        off = 0
        for kind, idx, xe, fe in el.table_groups:
            for q in idx:
                te.append(int(q) // 3)
                ta.append(int(q) % 3)
                tk.append(0 if kind == "k" else 1)
                toff.append(off)
                tn.append(len(xe))
            xs.append(xe)
            fs.append(fe)
            off += len(xe)
        self.nt = len(te)
        self.te, self.ta, self.tk, self.toff, self.tn = (np.array(a if a else [0], dtype=np.intc)
                                                         for a in (te, ta, tk, toff, tn))
        self.tx = np.concatenate(xs) if xs else np.zeros(1)
        self.tf = np.concatenate(fs) if fs else np.zeros(1)
        self.counted = np.ascontiguousarray(el.counted, dtype=np.intc)
        self.allowance = np.ascontiguousarray(el.allowance, dtype=float)
        self.stop = np.ascontiguousarray(((el.kb > 0) & np.isfinite(el.gap)).reshape(-1), dtype=np.intc)
        self.extras = np.zeros(3)
        self.offsets = np.zeros((4, NB))
        self._oy, self._os, self._ofail = np.zeros(84), np.zeros(NB), np.zeros(el.n)
        self._poy, self._pos, self._pofail, self._poff = (_p(a) for a in (self._oy, self._os, self._ofail, self.offsets))
        self._pextra = (_p(self.counted), _p(self.allowance), _p(self.stop), _p(self.extras))
        self.cpb = np.ascontiguousarray(model.topo.cp_body, dtype=np.intc)
        self.cpl = np.ascontiguousarray(model.topo.cp_local_m, dtype=float).reshape(-1)
        tr = model.track
        self.trk = np.array([tr._s[0], tr._ds, float(tr._s.size), tr.kappa_curve_1_m, tr.phi_curve_rad,
                             tr.s0_m, tr.s1_m])
        self.grid = [np.ascontiguousarray(a, dtype=float) for a in (tr._psi, tr._x, tr._y, tr._k, tr._dk)]
        self.gravity = float(model.gravity_m_s2)
        self.zero12 = np.zeros(12)
        self.zero36 = np.zeros(36)
        self.fields = np.zeros((11, 4))
        self.T = np.zeros((4, 3, 3))
        self.ds = np.zeros(4)
        self.ref = np.zeros(9 * 4)
        self._const = (_p(self.mass), _p(self.J), self.gravity, _p(self.fixed), self.E, _p(self.bi), _p(self.bj),
                       _p(self.arr["s_i"]), _p(self.arr["s_j"]), _p(self.arr["k"]), _p(self.arr["c"]),
                       _p(self.arr["preload"]), _p(self.gap), _p(self.arr["kb"]), _p(self.arr["d0"]))
        self._const2 = (_p(self.krot), _p(self.crot), _p(self.has_rot), _p(self.uni), _p(self.unip), self.nt,
                        _p(self.te), _p(self.ta),
                        _p(self.tk), _p(self.toff), _p(self.tn), _p(self.tx), _p(self.tf), model.n_cp, _p(self.cpb),
                        _p(self.cpl))
        self._grid = (_p(self.trk),) + tuple(_p(a) for a in self.grid)
        c = self._const
        self.struct = _Model(c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11], c[12],
                             c[13], c[14], *self._const2[:5], *self._const2[5:13], *self._const2[13:16],
                             *self._grid)
        self.sp = ctypes.addressof(self.struct)
        self.fast_rhs = lib.vk_rhs_m
        self.z12 = _p(self.zero12)
        self.z36 = _p(self.zero36)
        self.setup_step_buffers()
        self.cp_state = np.zeros((model.n_cp, 6))
        self._step_context(model)
        self._sy, self._ss, self._sfail, self._scp = np.zeros(84), np.zeros(4), np.zeros(el.n), np.zeros((model.n_cp, 3))
        self._psy, self._pss, self._psfail, self._pscp = (_p(a) for a in (self._sy, self._ss, self._sfail, self._scp))
        self._pt, self._pwhy, self._pcps = _p(self._t), _p(self._why), _p(self.cp_state)

    def _step_context(self, model):
        """The vs_ctx of vstep.c (self.vstep) with the control points; its contact and bogie-frame parts are
        filled by `_step_contact` at the first step (the model builds its parts after its kernel)."""
        self._ctx = ctx = _StepContext()
        ctx.ncp, ctx.cpb, ctx.cpl = model.n_cp, _p(self.cpb), _p(self.cpl)
        self._keep = []
        self._t = np.zeros(1)
        self._why = np.zeros(1, dtype=np.intc)
        self.vstep = ctypes.addressof(ctx)
        self.can_step = None
        self.bt_ready = False
        self.bt_ovl = np.zeros(1)
        self.bt_force = np.zeros((7, 3))
        self.bt_torque = np.zeros((7, 3))

    def _step_contact(self, model):
        """Contact and bogie-frame part data of vs_ctx; self.can_step False when the contact is not the
        compiled default one (then every step runs on the Python-driven path)."""
        c, ctx = model.contact, self._ctx
        self.can_step = True
        self._body_track_context(model)
        if c is not None:
            from .contact import WheelRailContact
            from .contact.ckernel import field_layout
            if type(c) is not WheelRailContact or c._kernel is None:
                self.can_step = False
                return
            self.cout = cout = np.zeros(field_layout(4)[1])
            self._keep += [c._prm, c._data, c._acc]
            ctx.use_contact, ctx.r0h = 1, float(model.wheelset_height_m)
            ctx.prm, ctx.tab, ctx.n_u, ctx.n_phi = _p(c._prm), _p(c._data), c._nu, c._np
            ctx.acc, ctx.cout = _p(c._acc), _p(cout)

    def _body_track_context(self, model):
        """The bogie-frame parts of vs_ctx (model.body_track: bodies 1 and 2 only, in their order), once."""
        bt, ctx = getattr(model, "body_track", None), self._ctx
        if self.bt_ready or bt is None:
            return
        if not set(bt.body.tolist()) <= {1, 2}:
            raise ValueError("VehicleKernel: the compiled bogie-frame part contacts take parts of bodies 1 and 2")
        order = np.concatenate([np.where(bt.body == b)[0] for b in (1, 2)])
        centres = np.ascontiguousarray(bt.centre_m[order], dtype=float)
        radii = np.ascontiguousarray(bt.radius_m[order], dtype=float)
        prm = np.ascontiguousarray(np.r_[bt.h_g, bt.k[0], bt.c[0], bt.mu[0], bt.k[1], bt.c[1], bt.mu[1], bt.v_reg,
                                         bt.ramp, bt.rails.reshape(-1)], dtype=float)
        self._keep += [centres, radii, prm]
        ctx.bt, ctx.bt_gate = 1, float(model.BODY_TRACK_GATE_DEPTH_M)
        ctx.bt_limit = 0.01 + 0.8 / 1.5 * abs(model.track.params.cant_m)
        ctx.bt_n[0], ctx.bt_n[1] = int((bt.body == 1).sum()), int((bt.body == 2).sum())
        ctx.bt_r[0], ctx.bt_r[1] = (float(bt.radius_m[bt.body == b].max(initial=0.0)) for b in (1, 2))
        ctx.bt_c, ctx.bt_rad, ctx.bt_prm, ctx.bt_ovl = _p(centres), _p(radii), _p(prm), _p(self.bt_ovl)
        self.bt_ready = True

    def body_track(self, model, y, s_ref, k=None):
        """Global forces and torques (7, 3) of the bogie-frame parts at state y (vstep.c vs_body_track: the
        same law and frames as VehicleModel._body_track_wrench), views of reused buffers; their accelerations
        added to k (84) in place when given. model._bt_overlap_m takes the largest rail overlap."""
        self._body_track_context(model)
        s_ref = np.ascontiguousarray(s_ref, dtype=np.float64)
        self.bt_ovl[0] = model._bt_overlap_m
        self.lib.vs_body_track(self.sp, self.vstep, _p(y), _p(s_ref), _p(self.bt_force), _p(self.bt_torque),
                               None if k is None else _p(k))
        model._bt_overlap_m = float(self.bt_ovl[0])
        return self.bt_force, self.bt_torque

    def steps(self, model, t_end, n):
        """Up to n internal steps of model (state, arc lengths, reference, time) in one call (vstep.c); the
        number done (< n: the next one needs the Python-driven path) and whether the control-point
        kinematics in self.cp_state are those of the new state."""
        if self.can_step is None:
            self._step_contact(model)
        if not self.can_step:
            return 0, False
        # the inputs are copied into buffers of constant address (a pointer lookup costs more than a copy)
        np.copyto(self._sy, model._y)
        np.copyto(self._ss, model._s_ws)
        np.copyto(self._sfail, model.elements.fail_time_s)
        np.copyto(self._scp, model._cp_force)
        self._t[0] = model.time_s
        self.bt_ovl[0] = model._bt_overlap_m
        done = self.lib.vs_steps(self.sp, self.vstep, self._pt, t_end, model.internal_step_s, n, self._psy,
                                 self._pss, self.pref, float(model.traction_force_N), self._psfail, self._pscp,
                                 int(model._cp_force_active), self._pcps, self._pwhy)
        model._y = self._sy.copy()
        model._s_ws = self._ss.copy()
        model.time_s = float(self._t[0])
        model._bt_overlap_m = float(self.bt_ovl[0])
        return done, int(self._why[0]) == 0

    # the contact output fields that vs_outputs reads (its enum VO_*, in this order)
    OUTPUT_FIELDS = ("Q_N", "Y_N", "state", "derailed", "wheel_force_N", "ground_force_N")

    def _output_buffers(self, model):
        """Buffers of constant address for vs_outputs (made at its first call)."""
        from .contact.ckernel import field_layout
        start = {name: a for name, a, _, _ in field_layout(4)[0]}
        self.lay = np.array([start[f] for f in self.OUTPUT_FIELDS], dtype=np.intc)
        self.x_nom = np.ascontiguousarray(model.topo.nominal_m[:, 0], dtype=float)
        self.out = np.zeros(len(model.output_names()))
        self.out_ds, self.out_sws, self.out_diag = np.zeros(4), np.zeros(4), np.zeros(2)
        self._pout = (_p(self.out_sws), _p(self.x_nom), self.pref, _p(self._ofail))
        self._pout2 = (_p(self.out_diag), _p(self.lay), self.out.size - (1 + 16 * NB + 32 + 7), _p(self.out),
                       _p(self.out_ds))

    def outputs(self, model):
        """VehicleModel.output_array in one call (vstep.c vs_outputs: flat ground, the compiled default contact,
        its diagnostics accumulated as by WheelRailContact.evaluate) at the model's state against the current
        reference self.ref; the speed loss (last entry) is left to the caller. The values in self.out (a reused
        buffer), the contact output in the step context's buffer; None when vs_outputs does not cover the
        model (then the caller takes the numpy-assembled path) or meets non-finite contact input."""
        if self.can_step is None:
            self._step_contact(model)
        if not self.can_step or model.contact is None:
            return None
        if not hasattr(self, "lay"):
            self._output_buffers(model)
        np.copyto(self._oy, model._y)
        np.copyto(self.out_sws, model._s_ws)
        np.copyto(self._ofail, model.elements.fail_time_s)
        self.out_diag[0], self.out_diag[1] = model.contact_diag
        bad = self.lib.vs_outputs(self.sp, self.vstep, model.time_s, self._poy, *self._pout, self.counted.size,
                                  *self._pextra[:3], float(model.traction_force_N), *self._pout2)
        return None if bad else self.out

    def body_offsets(self, y, s_guess, iterations=4):
        """(4, 7) rows s, y, z, yaw of the bodies relative to the track (vkernel.c vk_body_offsets), a reused
        buffer (y is copied into one: constant pointers, no per-call pointer lookups)."""
        np.copyto(self._oy, y)
        np.copyto(self._os, s_guess)
        self.lib.vk_body_offsets(self.sp, self._poy, self._pos, iterations, self._poff)
        return self.offsets

    def output_extras(self, model):
        """(3,) bogie 1 and 2 yaw relative to the carbody and the frame overlap (vkernel.c vk_output_extras: the
        formulas of VehicleModel.bogie_yaw_rel_carbody_rad_numpy / ForceElements.overlap_m), a reused buffer."""
        np.copyto(self._oy, model._y)
        np.copyto(self._ofail, model.elements.fail_time_s)
        self.lib.vk_output_extras(self.sp, model.time_s, self._poy, self._pofail, self.counted.size, *self._pextra)
        return self.extras

    def cp_kinematics(self, y):
        """(n_cp, 6) control-point positions and velocities at state y (vstep.c), in self.cp_state."""
        self.lib.vs_cp_kinematics(self.vstep, _p(y), _p(self.cp_state))
        return self.cp_state

    def rhs(self, t, y, traction, fail_time_s, cp_force, cp_active, cF=None, cM=None, T=None):
        out = np.empty(84)
        if cF is None:
            self.fast_rhs(self.sp, t, y.ctypes.data, traction, fail_time_s.ctypes.data, cp_force.ctypes.data,
                          cp_active, 0, self.z12, self.z12, self.z36, out.ctypes.data)
        else:
            self.fast_rhs(self.sp, t, y.ctypes.data, traction, fail_time_s.ctypes.data, cp_force.ctypes.data,
                          cp_active, 1, cF.ctypes.data, cM.ctypes.data, T.ctypes.data, out.ctypes.data)
        return out

    # ---- one RK4 internal step with preallocated buffers (no per-stage allocation) -------------------
    def setup_step_buffers(self):
        self.Y0 = np.zeros(84)
        self.Ys = np.zeros(84)
        self.Yn = np.zeros(84)
        self.K = [np.zeros(84) for _ in range(4)]
        self.pY0, self.pYs, self.pYn = _p(self.Y0), _p(self.Ys), _p(self.Yn)
        self.pK = [_p(k) for k in self.K]
        self.pfields, self.pT, self.pds, self.pref = _p(self.fields), _p(self.T), _p(self.ds), _p(self.ref)
        self.fields_rows = tuple(self.fields)

    def rk4_step(self, model, t, h, post=None):
        """Advance model._y by one RK4 step of h (contact through model.contact between the stages);
        post(y, k) may modify each stage derivative in place (initialisation damping)."""
        lib = self.lib
        np.copyto(self.Y0, model._y)
        fail = model.elements.fail_time_s
        pfail = fail.ctypes.data
        pcp = model._cp_force.ctypes.data
        cp_active = int(model._cp_force_active)
        tr = float(model.traction_force_N)
        contact = model.contact
        kin_cls = model._kinematics_cls
        r0h = model.wheelset_height_m
        sp = self.sp
        ys = (self.pY0, self.pYs, self.pYs, self.pYs)
        ts = (t, t + 0.5 * h, t + 0.5 * h, t + h)
        coef = (0.5 * h, 0.5 * h, h)
        bt_acc = contact._acc if getattr(model, "body_track", None) is not None else None   # deepest wheel
        bt_gate = model.BODY_TRACK_GATE_DEPTH_M if bt_acc is not None else 0.0
        for i in range(4):
            py = ys[i]
            if contact is not None:
                lib.vk_kinematics(py, self.pref, r0h, self.pfields, self.pT, self.pds)
                res = contact.evaluate(kin_cls(*self.fields_rows))
                fN = res.force_N
                mN = res.moment_Nm
                if not (fN.flags.c_contiguous and mN.flags.c_contiguous and fN.dtype == np.float64):
                    fN = np.ascontiguousarray(fN, dtype=float)
                    mN = np.ascontiguousarray(mN, dtype=float)
                self.fast_rhs(sp, ts[i], py, tr, pfail, pcp, cp_active, 1, fN.ctypes.data, mN.ctypes.data,
                              self.pT, self.pK[i])
                if bt_acc is not None and bt_acc[2] > bt_gate and model._body_track_engaged(None, self.Y0 if i == 0
                                                                                             else self.Ys):
                    model._body_track_add_derivative(self.Y0 if i == 0 else self.Ys, self.K[i])   # frame parts
            else:
                self.fast_rhs(sp, ts[i], py, tr, pfail, pcp, cp_active, 0, self.z12, self.z12, self.z36,
                              self.pK[i])
            if post is not None:
                post(self.Y0 if i == 0 else self.Ys, self.K[i])
            if i < 3:
                lib.vk_axpy(self.pY0, coef[i], self.pK[i], self.pYs)
        lib.vk_rk4_combine(self.pY0, h, self.pK[0], self.pK[1], self.pK[2], self.pK[3], self.pYn)
        return self.Yn.copy()

    def track_update(self, y, s):
        """Projection (1 iteration, in place on s) and the next step's reference, in one call."""
        self.lib.vk_track_update(self.sp, y.ctypes.data, s.ctypes.data, self.pref)

    def reference(self, s):
        s = np.ascontiguousarray(s, dtype=float)
        self.lib.vk_reference(*self._grid, _p(s), s.size, _p(self.ref))
        return s

    def kinematics(self, y, r0h):
        """fields (11,4), T (4,3,3), arc-length change (4,), all views of reused buffers."""
        np.copyto(self._oy, y)           # constant pointers (self.pref etc.: setup_step_buffers)
        self.lib.vk_kinematics(self._poy, self.pref, r0h, self.pfields, self.pT, self.pds)
        return self.fields, self.T, self.ds

    def project(self, y, s, iterations=1):
        self.lib.vk_project(*self._grid, _p(y), _p(s), iterations)
        return s
