"""WallModel: the wall FEM, its integrator, the impact contact and the moment outputs tied together.

One `step(dt)` advances the wall by dt in n = ⌈dt / internal_step⌉ equal sub-steps h = dt/n. Within the
step the control points move as p + v·τ from the position and velocity given by `set_points` (τ from
the start of the step). Every sub-step is implicit in the contact forces: the average-acceleration
end-of-sub-step deflection is linear in the new nodal loads (Eq. 10), so the normal forces of all points in
contact solve F = LN(δ̄(F), δ̄̇(F)) (Eq. 9) by Newton with the point compliances φᵢᵀK_eff⁻¹φⱼ; the wall and
the points see the same force at every sub-step end, whatever the step size.

Cost: only points that can reach the wall within the step (their distance from the wall line minus their
travel, against a bound of the wall deflection plus 1 mm) enter the contact search, which runs per point in
Python floats; a step with the wall exactly at rest and no such point skips the integration (exact).
Derived outputs (moments, node fields, point geometry: three groups) are computed once per step, each group
on its first access only; `output_epoch` changes whenever a step or a restore may change the wall state or the
point forces (a step of the wall at rest with nothing near, after such a step, changes neither), so that a
reader can keep what it filled at the same epoch (Wall.fmu).

Output timing: every output is the end-of-step value (time t + dt), e.g. `force_on_points_N` is the force
at the points' extrapolated positions p + v·dt against the wall state at t + dt. `mean_force_on_points_N`
is the step mean (the impulse the wall received over the step, trapezoidal like the integrator, divided by
dt), for a master that wants momentum-consistent coupling.
"""
from __future__ import annotations

import itertools
import math
from collections import OrderedDict

import numpy as np

from .assembly import assemble, rayleigh_coefficients
from .config import WallConfig
from .contact import (
    approach_speed,
    force_on_point,
    point_on_wall,
    solve_normal_forces,
    travel_sense,
    wall_coordinates,
    wall_distance_angle,
)
from .integrator import NewmarkIntegrator
from .mesh import WallMesh
from .moments import MomentRecovery

_ELEMENT_RESPONSE_CACHE = 64
_EPOCHS = itertools.count(1)      # WallModel.output_epoch values, unique in the process


class WallModel:
    """The derailment containment wall (paper section 2; docs/model.md, Wall) for n_points control points."""

    def __init__(self, cfg: WallConfig | None = None, n_points: int = 16):
        self.cfg = cfg = cfg if cfg is not None else WallConfig()
        if int(n_points) != n_points or n_points < 0:
            raise ValueError(f"WallModel: n_points must be a whole number ≥ 0, got {n_points}")
        self.n_points = N = int(n_points)
        self.mesh = WallMesh(cfg.length_m, cfg.height_m, cfg.element_length_m, cfg.rows)
        self.matrices = assemble(self.mesh, cfg.E_Pa, cfg.nu, cfg.rho_kg_m3, cfg.thickness_m)
        alpha, beta = rayleigh_coefficients(cfg.damping_ratio, cfg.damping_freq_low_Hz, cfg.damping_freq_high_Hz)
        self.rayleigh_alpha_1_s, self.rayleigh_beta_s = alpha, beta
        self.integrator = NewmarkIntegrator(self.matrices.M, self.matrices.K, alpha, beta)
        self.element = self.matrices.element
        self.moments = MomentRecovery(self.mesh, self.element, self.matrices.D_Nm, cfg.nu)
        self._center = (float(cfg.curve_center_x_m), float(cfg.curve_center_y_m))
        # the struck surface (the track-side face by default): δ of Eq. 4 and s_i = R α_i use this radius; on
        # the face s_i differs from the centre-line arc length by s/(2 R_w) ≈ 3e-5 (neglected, like the
        # curvature of the plate itself)
        self._R_struck_m = cfg.contact_radius_m
        self._n = self.mesh.n_free
        self._response_cache: OrderedDict = OrderedDict()
        self.messages: list[str] = []
        # inputs
        self._pv = np.zeros((N, 6))  # position and velocity of each point at the start of the step
        self._p0 = self._pv[:, :3]
        self._v0 = self._pv[:, 3:]
        self._active = np.zeros(N, dtype=bool)
        # state
        self.time_s = 0.0
        self._anchored = False
        self._theta0 = 0.0
        self._sense = 1.0
        self._in_contact = np.zeros(N, dtype=bool)
        self._approach = np.full(N, cfg.min_approach_speed_m_s)
        self._F_N = np.zeros(N)
        self._force = np.zeros((N, 3))
        self._dt_last = (1.0, 1.0)  # (h, dt) of the last step, for the mean force
        self._outside = np.zeros(N, dtype=bool)
        self._p_end = np.zeros((N, 3))
        self._last_candidates: list = []  # (i, φ, dofs, δ) examined in the last sub-step
        # work buffers (no allocation of these per step)
        self._max_element_m = max(self.mesh.a_m, self.mesh.b_m)
        self._force_start = np.zeros((N, 3))
        self._force_sum = np.zeros((N, 3))
        self._F_N_new = np.zeros(N)
        self._in_contact_new = np.zeros(N, dtype=bool)
        self._q_next = np.zeros(self._n + 1)
        self._steps = 0
        self._out_step = -1
        self._out: dict = {}
        self._moments_at_rest: dict | None = None       # Eqs. 11-13 of x = 0, computed on first use
        # output_epoch: changes whenever a step or a restore may change the wall state or the point forces (a
        # step that finds the wall at rest and nothing near, after such a step, changes neither)
        self.output_epoch = next(_EPOCHS)
        self._quiet = False
        self._bounds_after = None      # (steps, x_max, v_max) of the state after a step that left it unchanged

    # -- inputs -------------------------------------------------------------------------------------------
    def set_points(self, position_m, velocity_m_s, active=None) -> None:
        """Control points at the current time: positions (N,3) m and velocities (N,3) m/s in the global
        frame, `active` (N,) bool (default all); inactive points get no force and no outputs."""
        N = self.n_points
        p = np.asarray(position_m, dtype=float)
        v = np.asarray(velocity_m_s, dtype=float)
        if p.shape != (N, 3) or v.shape != (N, 3):
            raise ValueError(
                f"WallModel.set_points: positions and velocities must be ({N}, 3) arrays, "
                f"got {p.shape} and {v.shape}"
            )
        a = np.ones(N, dtype=bool) if active is None else np.asarray(active, dtype=bool).reshape(N)
        if not (np.isfinite(p).all() and np.isfinite(v).all()):  # only the active points must be finite
            bad = np.flatnonzero(a & ~(np.isfinite(p).all(axis=1) & np.isfinite(v).all(axis=1)))
            if bad.size:
                raise ValueError(
                    f"WallModel.set_points: non-finite position or velocity of active control point(s) "
                    f"{(bad + 1).tolist()} (1-based) at t = {self.time_s:.6g} s"
                )
        self._p0[:] = p
        self._v0[:] = v
        self._active[:] = a

    # -- stepping -----------------------------------------------------------------------------------------
    def step(self, dt_s: float) -> None:
        """Advance the wall by dt_s (internal sub-steps of at most cfg.internal_step_s)."""
        if not (dt_s > 0 and math.isfinite(dt_s)):
            raise ValueError(f"WallModel.step: dt must be a positive finite time, got {dt_s!r} s")
        n_sub = max(1, math.ceil(dt_s / self.cfg.internal_step_s - 1e-9))
        # rounded to 12 significant digits, so that steps differing only by round-off (t_{n+1} − t_n
        # computed by a master) share one factorisation and one set of cached element responses
        h = float(f"{dt_s / n_sub:.12g}")
        integ = self.integrator
        # which active points can reach the wall during this step? |δ(τ) − δ(0)| ≤ |v_xy|·τ, and the wall
        # deflection at a point is estimated generously by the largest nodal DOF value times (1 + element
        # size), plus twice its largest rate times dt, plus 1 mm
        has_near = False
        near_pts = margin = x_max = v_max = None
        at_rest = integ.at_rest()
        if self._active.any():
            # x = ẋ = 0 exactly at rest: their largest magnitudes are 0
            x_max, v_max = (0.0, 0.0) if at_rest else np.abs(integ.state[:2]).max(axis=1).tolist()
            margin = (1.0 + self._max_element_m) * (x_max + 2.0 * dt_s * v_max) + 1e-3
            p0, v0 = self._p0, self._v0
            reach = (np.hypot(p0[:, 0] - self._center[0], p0[:, 1] - self._center[1]) - self._R_struck_m
                     + np.hypot(v0[:, 0], v0[:, 1]) * dt_s)
            near = self._active & (reach > -margin)
            has_near = bool(near.any())
            if has_near:  # (i, x0, y0, z0, vx, vy, vz) in Python floats for the sub-step loop
                near = np.flatnonzero(near)
                near_pts = [(i, *pv) for i, pv in zip(near.tolist(), self._pv[near].tolist())]
        self._last_candidates = []
        quiet = not has_near and at_rest
        if quiet:
            # the wall is exactly at rest and nothing can touch it: every sub-step would return x = ẋ = 0
            if not self._quiet:      # after a quiet step all of these are zero (restore_state resets _quiet)
                self._clear_contacts()
                self._force_start.fill(0.0)
                self._force_sum.fill(0.0)
            self.time_s += dt_s
        else:
            self._force_start[:] = self._force
            self._force_sum.fill(0.0)
            for k in range(1, n_sub + 1):
                integ.free_increment(h)
                q_next = None
                if has_near:
                    q_next = self._contact_substep(h, k * h, near_pts, margin, k == n_sub)
                else:
                    self._clear_contacts()
                integ.commit(h, q_next)
                self.time_s += h
                self._force_sum += self._force
        self._dt_last = (h, dt_s)
        self._p_end[:] = self._p0 + self._v0 * dt_s
        self._steps += 1
        if not (quiet and self._quiet):      # forces and state as after the last step: the same outputs
            self.output_epoch = next(_EPOCHS)
        self._quiet = quiet
        self._bounds_after = (self._steps, x_max, v_max) if quiet and margin is not None else None

    def _clear_contacts(self) -> None:
        if self._in_contact.any() or self._outside.any() or self._F_N.any():
            self._in_contact.fill(False)
            self._outside.fill(False)
            self._F_N.fill(0.0)
            self._force.fill(0.0)

    def _element_response(self, h: float, element: int) -> np.ndarray:
        """K_eff⁻¹ E_eᵀ: the displacement response (n+1, 12) to unit loads on the 12 element DOFs."""
        key = (h, element)
        X = self._response_cache.get(key)
        if X is not None:
            self._response_cache.move_to_end(key)
            return X
        n = self._n
        dofs = self.mesh.element_dofs[element]
        B = np.zeros((n, 12))
        free = dofs < n
        B[dofs[free], np.flatnonzero(free)] = 1.0
        X = np.zeros((n + 1, 12))
        X[:n] = self.integrator.solve(h, B)
        self._response_cache[key] = X
        if len(self._response_cache) > _ELEMENT_RESPONSE_CACHE:
            self._response_cache.popitem(last=False)
        return X

    def _try_anchor(self, pts, t_s: float) -> None:
        """Eq. 5: the first point beyond the wall line and within its height fixes θ₀ and the sense σ
        (of several in the same sub-step, the deepest). pts: (i, x, y, z, vx, vy, vz, δ) per near point."""
        cfg = self.cfg
        can = [p for p in pts if p[7] > 0 and 0.0 <= p[3] - cfg.base_height_m <= cfg.height_m]
        if not can:
            return
        i0, x, y, z, vx, vy, vz, _ = max(can, key=lambda p: p[7])
        self._anchored = True
        self._theta0 = math.atan2(y - self._center[1], x - self._center[0])
        self._sense = travel_sense((x, y), (vx, vy), self._center)
        self.messages.append(
            f"t = {t_s:.6f} s: first impact of control point {i0 + 1} on the wall; wall frame anchored "
            f"there at x_w = {cfg.x_w0_m:g} m (Eqs. 5-6)"
        )

    def _contact_substep(self, h: float, tau: float, near_pts: list, margin: float, last: bool):
        """Contact at the end of a sub-step (Eqs. 4–10): adds the contact response to integrator.dx_ext, sets
        the point forces and returns the nodal load vector Q_{n+1} (Eq. 10), or None without contact.

        The points near the wall are few, so each is handled in Python floats (contact.point_on_wall,
        mesh.locate_point, element.shape_point), which costs far less than numpy calls on arrays of one
        or two entries."""
        cfg = self.cfg
        t_end = self.time_s + h
        cx, cy = self._center
        pts = []
        for i, x0, y0, z0, vx, vy, vz in near_pts:
            x, y = x0 + vx * tau, y0 + vy * tau
            pts.append((i, x, y, z0 + vz * tau, vx, vy, vz, math.hypot(x - cx, y - cy) - self._R_struck_m))  # Eq. 4
        if not self._anchored:
            self._try_anchor(pts, t_end)
            if not self._anchored:  # beyond the wall line, but above or below the wall
                self._clear_contacts()
                self._flag_outside([p for p in pts if p[7] > 0], t_end)
                return None
        self._force.fill(0.0)
        F_N = self._F_N_new
        F_N.fill(0.0)
        in_contact = self._in_contact_new
        in_contact.fill(False)
        outside = []
        hits = []
        state = self.integrator.state
        for pt in pts:
            i, x, y, z, vx, vy, vz, d = pt
            if d <= -margin:
                continue
            d, ddot, nx, ny, xw, yw = point_on_wall(x, y, z, vx, vy, self._center, self._R_struck_m, self._theta0,
                                                    self._sense, cfg.x_w0_m, cfg.base_height_m)
            e, xi, eta, inside = self.mesh.locate_point(xw, yw)
            if not inside:
                if d > 0:
                    outside.append(pt)
                continue
            phi = self.element.shape_point(xi, eta)  # Eq. 7
            dofs = self.mesh.element_dofs[e]
            if last:  # for the end-of-step penetration output
                self._last_candidates.append((i, phi, dofs, d))
            x_w, v_w, dx_w = (state[:, dofs] @ phi).tolist()  # x, ẋ and the free Δx at the point
            dbar = d - (x_w + dx_w)  # Eq. 8, before the new contact forces act
            if dbar > 0.0:
                if not self._in_contact[i] and dbar > cfg.thickness_m:
                    outside.append(pt)  # first touch deeper than the wall is thick: behind the wall
                    continue
                if not self._in_contact[i]:  # a new episode: δ̇(−) = approach speed now, bounded below
                    self._approach[i] = approach_speed(ddot - v_w, cfg.min_approach_speed_m_s)
                    F0 = 0.0
                else:
                    F0 = float(self._F_N[i])
                hits.append((i, e, phi, dofs, dbar, ddot - (2.0 / h) * dx_w + v_w, F0, nx, ny, vx, vy, vz))
        q_next = self._solve_contacts(h, hits, F_N, in_contact, t_end) if hits else None
        self._flag_outside(outside, t_end)
        self._in_contact, self._in_contact_new = in_contact, self._in_contact
        self._F_N, self._F_N_new = F_N, self._F_N
        return q_next

    def _solve_contacts(self, h, hits, F_N, in_contact, t_end):
        """The implicit Lankarani–Nikravesh forces of the penetrating points (Eq. 9), the point forces
        (normal + friction) and the nodal loads (Eq. 10); adds the response to integrator.dx_ext."""
        cfg = self.cfg
        integ = self.integrator
        idx = [hit[0] for hit in hits]
        # Z[j]: displacement response to a unit force at point j; G[i, j] = φᵢᵀ K_eff⁻¹ φⱼ (m/N)
        Z = np.array([self._element_response(h, hit[1]) @ hit[2] for hit in hits])
        G = np.array([Z[:, hit[3]] @ hit[2] for hit in hits])
        F, ok = solve_normal_forces(
            np.array([hit[4] for hit in hits]), np.array([hit[5] for hit in hits]), G, 2.0 / h,
            self._approach[idx], cfg.H_c_N_per_m1_5, cfg.restitution, np.array([hit[6] for hit in hits]),
        )
        if not ok:
            self.messages.append(f"t = {t_end:.6f} s: contact force iteration did not converge for control "
                                 f"point(s) {[i + 1 for i in idx]}")
        dbar_end = np.array([hit[4] for hit in hits]) - G @ F  # δ̄ at the end of the sub-step
        q = self._q_next
        q.fill(0.0)
        integ.dx_ext += F @ Z
        for (i, e, phi, dofs, _, _, _, nx, ny, vx, vy, vz), Fi, pen in zip(hits, F.tolist(), dbar_end):
            F_N[i] = Fi
            in_contact[i] = pen > 0.0
            if Fi > 0.0:
                q[dofs] += Fi * phi  # Eq. 10 (distinct DOFs per element; clamped ones land in the dummy slot)
                self._force[i] = force_on_point(Fi, nx, ny, vx, vy, vz, cfg.friction_coefficient,
                                                cfg.friction_slip_speed_m_s)
        q[-1] = 0.0
        return q[: self._n]

    def _flag_outside(self, pts: list, t_s: float) -> None:
        """Set the outside-portion flags to the points pts (i, x, y, z, vx, vy, vz, δ); a message for each
        point that newly left the portion."""
        was = self._outside
        if not pts and not was.any():
            return
        now = np.zeros(self.n_points, dtype=bool)
        for i, x, y, z, _, _, _, d in pts:
            now[i] = True
            if not was[i]:
                self.messages.append(self._outside_message(i, (x, y, z), d, t_s))
        self._outside = now

    def _outside_message(self, i: int, p, delta: float, t_s: float) -> str:
        cfg = self.cfg
        where = f"at global ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, δ = {delta * 1e3:.1f} mm beyond the wall line"
        if self._anchored:
            xw, yw = wall_coordinates(math.atan2(p[1] - self._center[1], p[0] - self._center[0]), p[2],
                                      self._theta0, self._sense, self._R_struck_m, cfg.x_w0_m, cfg.base_height_m)
            where += f", wall coordinates x_w = {float(xw):.3f} m, y_w = {float(yw):.3f} m"
        else:
            where += f", y_w = {p[2] - cfg.base_height_m:.3f} m"
        if delta > cfg.thickness_m:
            what = (f"first reached the wall deeper than its thickness ({cfg.thickness_m:g} m): it is behind "
                    f"the wall (passed over the top or round an end?)")
        else:
            what = (f"is outside the modelled wall portion (x_w in [0, {cfg.length_m:g}] m, "
                    f"y_w in [0, {cfg.height_m:g}] m)")
        return f"t = {t_s:.6f} s: control point {i + 1} {what} {where}; no contact force is applied there"

    # -- rollback -----------------------------------------------------------------------------------------
    def save_state(self) -> dict:
        """Everything that determines future outputs (wall state, contact episodes, the Eq. 5 anchor)."""
        return {
            "time_s": self.time_s,
            "integrator": self.integrator.save_state(),
            "anchored": self._anchored,
            "theta0": self._theta0,
            "sense": self._sense,
            "in_contact": self._in_contact.copy(),
            "approach": self._approach.copy(),
            "F_N": self._F_N.copy(),
            "force": self._force.copy(),
            "force_start": self._force_start.copy(),
            "force_sum": self._force_sum.copy(),
            "dt_last": self._dt_last,
            "outside": self._outside.copy(),
            "p_end": self._p_end.copy(),
            "pv": self._pv.copy(),
            "active": self._active.copy(),
            "steps": self._steps,
            "last_candidates": list(self._last_candidates),
        }

    def restore_state(self, state: dict) -> None:
        """Return to a state from save_state() (messages already emitted are not withdrawn)."""
        self.time_s = state["time_s"]
        self.integrator.restore_state(state["integrator"])
        self._anchored = state["anchored"]
        self._theta0 = state["theta0"]
        self._sense = state["sense"]
        self._dt_last = state["dt_last"]
        for name in ("in_contact", "approach", "F_N", "force", "force_start", "force_sum", "outside", "p_end",
                     "pv", "active"):
            getattr(self, "_" + name)[...] = state[name]
        self._steps = state["steps"]
        self._last_candidates = list(state["last_candidates"])
        self._out_step = -1
        self.output_epoch = next(_EPOCHS)
        self._quiet = False
        self._bounds_after = None

    # -- outputs ------------------------------------------------------------------------------------------
    def pop_messages(self) -> list[str]:
        """Messages (first impact, points outside the modelled portion, ...) since the last call."""
        out, self.messages = self.messages, []
        return out

    def _outputs(self, group: str) -> dict:
        """One group of derived end-of-step outputs ("moments", "geometry" or "nodes"), computed once per
        step and only when first read."""
        if self._out_step != self._steps:
            self._out = {}
            self._out_step = self._steps
        got = self._out.get(group)
        if got is None:
            got = self._out[group] = getattr(self, "_compute_" + group)()
        return got

    def _compute_moments(self) -> dict:
        """Eqs. 11-13 at the end of the step; a wall exactly at rest has the moments of x = 0, computed once."""
        if self.integrator.at_rest():
            if self._moments_at_rest is None:
                self._moments_at_rest = self._moments_of(self.integrator.x_ext)
            return self._moments_at_rest
        return self._moments_of(self.integrator.x_ext)

    def _moments_of(self, x) -> dict:
        base = self.moments.base_moment(x)
        base.setflags(write=False)
        return {"base": base, "M_tot": self.moments.total_moment(x), "M_star": float(np.max(np.abs(base)))}

    def _compute_geometry(self) -> dict:
        pen, xw, yw = self._point_geometry()
        return {"pen": pen, "xw": xw, "hw": yw}

    def _compute_nodes(self) -> dict:
        x = self.integrator.x_ext
        return {"w": x[self.mesh.w_dof_of_node], "thx": x[self.mesh.node_dofs[:, 1]],
                "thy": x[self.mesh.node_dofs[:, 2]], "F": self.integrator.q_prev_ext[self.mesh.w_dof_of_node]}

    NO_POINT_GAP_M = 1.0e9     # the gap reported when no point is active

    def clearance(self, position_m, velocity_m_s, active) -> tuple[float, float]:
        """(gap m, closing speed m/s) of the active points at the given positions/velocities (N,3) against
        the struck face now: gap = min_i (−δ_i) − (bound of the wall deflection + 1 mm), δ of Eq. 4 (≤ 0 in
        contact or beyond the wall line); closing speed = max(0, max_i dδ_i/dt) + a bound of the wall's speed
        towards the track (the same bounds as the near test of ``step``). (NO_POINT_GAP_M, 0) without points."""
        act = np.asarray(active, dtype=bool)
        if not act.any():
            return self.NO_POINT_GAP_M, 0.0
        p = np.asarray(position_m, dtype=float)
        v = np.asarray(velocity_m_s, dtype=float)
        if not act.all():
            p, v = p[act], v[act]
        rx, ry = p[:, 0] - self._center[0], p[:, 1] - self._center[1]
        r = np.hypot(rx, ry)
        delta = r - self._R_struck_m
        rate = (rx * v[:, 0] + ry * v[:, 1]) / np.maximum(r, 1e-300)
        b = self._bounds_after
        if b is not None and b[0] == self._steps:     # the state the last (quiet) step found and left
            x_max, v_max = b[1], b[2]
        else:
            x_max, v_max = np.abs(self.integrator.state[:2]).max(axis=1).tolist()
        grow = 1.0 + self._max_element_m
        gap = float(-delta.max()) - (grow * x_max + 1e-3)
        return gap, max(0.0, float(rate.max())) + grow * v_max

    @property
    def force_on_points_N(self) -> np.ndarray:
        """(N,3) force ON the vehicle at each point, global frame (normal + friction), end of step."""
        return self._force

    @property
    def mean_force_on_points_N(self) -> np.ndarray:
        """(N,3) mean force on the points over the last step: the impulse / dt, trapezoidal over the
        sub-steps as the integrator applies the loads."""
        h, dt = self._dt_last
        return (self._force_sum + 0.5 * (self._force_start - self._force)) * (h / dt)

    @property
    def normal_force_N(self) -> np.ndarray:
        """(N,) Eq. 9 normal force magnitude at each point, end of step."""
        return self._F_N

    @property
    def impact_force_N(self) -> float:
        """Sum of the normal force magnitudes now (N)."""
        return float(self._F_N.sum())

    @property
    def base_moment_Nm_per_m(self) -> np.ndarray:
        """M_y along the base at the base nodes x = 0, a, ..., L (N·m/m), moments.py sign convention."""
        return self._outputs("moments")["base"]

    @property
    def base_x_m(self) -> np.ndarray:
        """x_w of the base_moment_Nm_per_m entries (m)."""
        return self.moments.base_x_m

    @property
    def M_tot_Nm(self) -> float:
        """Eq. 13: ∫ M_y dx along the base now (N·m)."""
        return self._outputs("moments")["M_tot"]

    @property
    def M_star_N_m_per_m(self) -> float:
        """M* = max |M_y| along the base now (N·m/m)."""
        return self._outputs("moments")["M_star"]

    def _point_geometry(self):
        """(δ̄ or δ, x_w, y_w) of every point at the end of the step. δ̄ = δ − w (Eq. 8) with the final wall
        state for the points the contact search examined in the last sub-step (those within the contact
        margin of the wall line, on the portion); δ (Eq. 4) for the others."""
        cfg = self.cfg
        N = self.n_points
        act = self._active
        pen, xw, yw = np.zeros(N), np.zeros(N), np.zeros(N)
        if not act.any():
            return pen, xw, yw
        P = self._p_end[act]
        delta, theta = wall_distance_angle(P, self._center, self._R_struck_m)
        pen[act] = delta
        yw[act] = P[:, 2] - cfg.base_height_m
        if self._anchored:
            xw[act], _ = wall_coordinates(theta, P[:, 2], self._theta0, self._sense, self._R_struck_m, cfg.x_w0_m,
                                          cfg.base_height_m)
        x_ext = self.integrator.x_ext
        for i, phi, dofs, d in self._last_candidates:
            pen[i] = d - phi @ x_ext[dofs]
        return pen, xw, yw

    @property
    def penetration_m(self) -> np.ndarray:
        """(N,) δ̄ of Eq. 8 (m, > 0 in contact), end of step, for points within the contact margin of the
        wall line (1 mm plus a bound of the wall deflection) and on the portion; δ of Eq. 4 for the other
        active points (farther from the wall than its deflection, so δ̄ < 0 too); 0 for inactive points."""
        return self._outputs("geometry")["pen"]

    @property
    def contact(self) -> np.ndarray:
        """(N,) bool: point in contact (δ̄ > 0, F_N from Eq. 9) at the end of the step."""
        return self._in_contact

    @property
    def xw_m(self) -> np.ndarray:
        """(N,) x_w of Eq. 6 (m); 0 before the first impact and for inactive points. End of step."""
        return self._outputs("geometry")["xw"]

    @property
    def hw_m(self) -> np.ndarray:
        """(N,) y_w = z − h_b of Eq. 6 (m), height above the wall base; 0 for inactive points. End of step."""
        return self._outputs("geometry")["hw"]

    @property
    def outside_portion(self) -> np.ndarray:
        """(N,) bool: point beyond the wall line (δ > 0) but off the modelled portion, or first reaching it
        deeper than the wall thickness (behind the wall); no force is applied (end of step)."""
        return self._outside

    @property
    def anchored(self) -> bool:
        """True once the first impact has fixed the wall frame (Eq. 5)."""
        return self._anchored

    @property
    def node_xy_m(self) -> np.ndarray:
        """(n_nodes, 2) wall-frame coordinates (x_w, y_w) of the mesh nodes, numbering of mesh.py."""
        return self.mesh.node_xy_m

    @property
    def node_w_m(self) -> np.ndarray:
        """(n_nodes,) out-of-plane deflection w of every node (m, positive away from the track)."""
        return self._outputs("nodes")["w"]

    @property
    def node_thx_rad(self) -> np.ndarray:
        """(n_nodes,) nodal rotation θx = ∂w/∂y of every node (rad; 0 at the clamped base)."""
        return self._outputs("nodes")["thx"]

    @property
    def node_thy_rad(self) -> np.ndarray:
        """(n_nodes,) nodal rotation θy = −∂w/∂x of every node (rad; 0 at the clamped base)."""
        return self._outputs("nodes")["thy"]

    @property
    def node_F_N(self) -> np.ndarray:
        """(n_nodes,) nodal impact forces Q_i,s of Eq. 10 on the w DOFs (N), end of step; 0 at the base."""
        return self._outputs("nodes")["F"]

    def moments_at(self, x_w_m, y_w_m):
        """Eq. 11 at wall points: (M_x, M_y, M_xy) in N·m/m (moments.py sign convention)."""
        return self.moments.moments_at(x_w_m, y_w_m, self.integrator.x_ext)

    def energy_J(self) -> float:
        """Kinetic + strain energy of the wall (J)."""
        return self.integrator.energy_J()
