"""Contacts of bogie and wheelset parts with the rails and the ground after a derailment (issue 13 item 4).

Each part is a sphere (centre fixed in its body, radius). The axle parts — axle boxes and the axle-hung
gearbox housing, centred on the axle so that the wheelset's spin does not move them — are evaluated with
the wheel contact of their wheelset (model.py, kernel.c; parameters in ContactParameters.part_* /
axlebox_* / gearbox_*); the bogie-frame underside points are :class:`BodyTrackContact` here (the vehicle
evaluates them in model.py). Both use the law below, against, in the track frame of the part (y lateral,
z up from the top-of-rail plane):

* the ground plane z = −ground_depth_m (as the derailed wheels: ContactParameters.ground_*), and
* each rail as a rigid, fixed box in the cross-section, from the gauge face to the field edge of the head
  (the wheel–rail contact's rail spans) and from the top of rail down to the ground (head, web and foot
  taken as one block: a part reaches the web only after the head).

Law (Eq. B1), per part and obstacle, with p the overlap of the sphere with the obstacle along the normal n
(outward of the obstacle) and ṗ its rate:
    N = max(k p + c ṗ·clip(p / ramp, 0, 1), 0),   F_t = −μ N v_t / √(|v_t|² + v_reg²),   F = N n + F_t
a unilateral linear spring–damper (no force apart, no jump at touch-down) with regularised Coulomb friction.
The rail law is stiff steel-on-steel (its penetration is meant to stay small: it is reported in full as
unresisted overlap, ``overlap_m``); the ground law is the ballast law of the wheels, whose sinkage is its own.

Parameters (SI; sources):
  rail_stiffness_N_m = 1.0e8 — local stiffness of a steel part bearing on a rail head (plate bending +
    contact), order 1e8 N/m as the frame seat of the axle box (etr500.yaml axlebox_seat.stiffness);
    assumption, range tried 1e7–1e9 in the tests' equilibrium checks.
  rail_damping_N_s_m = 2.5e5 — ≈ 0.3 of critical for a 1840 kg wheelset on 1e8 N/m (assumption).
  rail_friction = 0.4 — dry steel on steel (handbook 0.4–0.6; assumption at the lower end).
  ramp_m = 0.002 — damping ramp-in over the first 2 mm of overlap (numerical: no force jump).
  ground: stiffness, damping, μ_g, regularisation of ContactParameters (the wheels' ballast law).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["BodyPart", "BodyTrackContact", "etr500_frame_parts", "sphere_contacts"]


@dataclass(frozen=True)
class BodyPart:
    """A contact sphere: name, body index (model.py body order), centre in the body frame [m], radius [m]."""
    name: str
    body: int
    centre_m: tuple
    radius_m: float


def etr500_frame_parts(semi_wheelbase_m: float, box_semi_span_m: float, bogie_cg_height_m: float) -> list:
    """Bogie-frame underside of the ETR 500 power car (bodies 1, 2). Dimensions are assumptions (no drawing
    found): 0.05 m spheres under the side members (y = ±box_semi_span) 0.75 m either side of the bogie
    centre and at the frame ends (x = ±(semi_wheelbase + 0.45 m)), their lowest points 0.30 m above the
    rail top at nominal height (side members dropped between the axles; range 0.25–0.40 m).
    Brake discs are taken as wheel-mounted (inside the wheel contour, carried by the wheel contact;
    assumption — axle-mounted discs would be further axle parts like the gearbox)."""
    parts = []
    r_u = 0.05
    dz = -(bogie_cg_height_m - 0.30 - r_u)
    for k in (1, 2):
        for xname, x in (("front_end", semi_wheelbase_m + 0.45), ("front", 0.75), ("rear", -0.75),
                         ("rear_end", -(semi_wheelbase_m + 0.45))):
            for side, sy in (("left", 1.0), ("right", -1.0)):
                parts.append(BodyPart(f"frame.b{k}.{xname}_{side}", k, (x, sy * box_semi_span_m, dz), r_u))
    return parts


class BodyTrackContact:
    """Forces of the parts (Eq. B1) for their track-frame positions and velocities (vectorised)."""

    def __init__(self, parts, rail_spans_m, ground_depth_m: float, ground_stiffness_N_m: float,
                 ground_damping_N_s_m: float, ground_friction: float, slip_regularisation_m_s: float,
                 rail_stiffness_N_m: float = 1.0e8, rail_damping_N_s_m: float = 2.5e5, rail_friction: float = 0.4,
                 ramp_m: float = 0.002):
        self.parts = list(parts)
        self.names = [p.name for p in self.parts]
        self.body = np.array([p.body for p in self.parts], dtype=int)
        self.centre_m = np.array([p.centre_m for p in self.parts], dtype=float).reshape(-1, 3)
        self.radius_m = np.array([p.radius_m for p in self.parts], dtype=float)
        self.rails = np.asarray(rail_spans_m, dtype=float).reshape(2, 2)     # [[lo, hi] left, [lo, hi] right]
        for name, v in (("ground_depth_m", ground_depth_m), ("rail_stiffness_N_m", rail_stiffness_N_m),
                        ("ramp_m", ramp_m), ("slip_regularisation_m_s", slip_regularisation_m_s)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"BodyTrackContact: {name} = {v!r} must be a positive number.")
        self.h_g = float(ground_depth_m)
        self.k = np.array([float(ground_stiffness_N_m), float(rail_stiffness_N_m)])
        self.c = np.array([float(ground_damping_N_s_m), float(rail_damping_N_s_m)])
        self.mu = np.array([float(ground_friction), float(rail_friction)])
        self.v_reg = float(slip_regularisation_m_s)
        self.ramp = float(ramp_m)

    def forces(self, pos_m, vel_m_s):
        """pos_m, vel_m_s (P,3): part centres and velocities in their track frames (z from the top-of-rail
        plane). Returns (force_N (P,3,3) on each part from [ground, left rail, right rail], arm_m (P,3,3)
        from the centre to each contact point, overlap_m (P,) largest rail overlap)."""
        return sphere_contacts(pos_m, vel_m_s, self.radius_m, self.rails, self.h_g, self.k, self.c, self.mu,
                               self.v_reg, self.ramp)

    def wrench(self, pos_m, vel_m_s):
        """Total force (P,3) and moment about the part centre (P,3) in track axes, and overlap_m (P,)."""
        F, arm, overlap = self.forces(pos_m, vel_m_s)
        M = np.stack([arm[..., 1] * F[..., 2] - arm[..., 2] * F[..., 1], arm[..., 2] * F[..., 0] - arm[..., 0] * F[..., 2],
                      arm[..., 0] * F[..., 1] - arm[..., 1] * F[..., 0]], axis=-1)
        return F.sum(1), M.sum(1), overlap


_FACE_NORMALS = np.array([[0.0, 1.0], [-1.0, 0.0], [1.0, 0.0]])


def _obstacles(y, z, rad, rails, h_g):
    """Overlap p (P,3) and outward normal (P,3,2) [y, z] of spheres against [ground, left rail, right rail]
    (rails: boxes [lo, hi] x [-h_g, 0] in the cross-section)."""
    P = y.size
    p = np.empty((P, 3))
    n = np.zeros((P, 3, 2))
    p[:, 0] = rad - (z + h_g)
    n[:, 0, 1] = 1.0
    qz = np.clip(z, -h_g, 0.0)
    dz = z - qz
    for r in range(2):
        lo, hi = rails[r]
        dy = y - np.clip(y, lo, hi)
        d = np.hypot(dy, dz)
        outside = d > 0.0
        # centre inside the box: pushed out through the nearest face (top, gauge side or field side)
        faces = np.stack([-z, y - lo, hi - y], axis=1)
        f = np.argmin(faces, axis=1)
        fn = _FACE_NORMALS[f]
        dsafe = np.where(outside, d, 1.0)
        p[:, 1 + r] = np.where(outside, rad - d, rad + faces[np.arange(P), f])
        n[:, 1 + r, 0] = np.where(outside, dy / dsafe, fn[:, 0])
        n[:, 1 + r, 1] = np.where(outside, dz / dsafe, fn[:, 1])
    return p, n


def sphere_contacts(pos_m, vel_m_s, radius_m, rails, h_g, k, c, mu, v_reg, ramp, rail_present=None):
    """Eq. B1 for spheres (P,) at track-frame centres pos (P,3) moving at vel (P,3) (the centre velocity is
    the slip velocity: the parts do not spin) against [ground, left rail, right rail]; k, c, mu: (ground,
    rail) pairs; rail_present: None or (P,2) bool, False where a sphere has no rail on that side (no force,
    no overlap). Returns force (P,3,3), arm from the centre to the contact point (P,3,3), rail overlap (P,)."""
    pos = np.asarray(pos_m, dtype=float).reshape(-1, 3)
    vel = np.asarray(vel_m_s, dtype=float).reshape(-1, 3)
    rad = np.asarray(radius_m, dtype=float)
    p, n = _obstacles(pos[:, 1], pos[:, 2], rad, rails, h_g)
    if rail_present is not None:
        p[:, 1:] = np.where(rail_present, p[:, 1:], -np.inf)
    kind = np.array([0, 1, 1])
    vn = vel[:, None, 1] * n[:, :, 0] + vel[:, None, 2] * n[:, :, 1]
    pp = np.maximum(p, 0.0)
    N = np.maximum(k[kind] * pp - c[kind] * vn * np.clip(pp / ramp, 0.0, 1.0), 0.0)
    N = np.where(p > 0.0, N, 0.0)
    vt = np.stack([np.broadcast_to(vel[:, None, 0], vn.shape), vel[:, None, 1] - vn * n[:, :, 0],
                   vel[:, None, 2] - vn * n[:, :, 1]], axis=-1)
    fr = mu[kind] * N / np.sqrt((vt * vt).sum(-1) + v_reg ** 2)
    F = -fr[..., None] * vt
    F[..., 1] += N * n[:, :, 0]
    F[..., 2] += N * n[:, :, 1]
    arm = np.zeros(F.shape)
    arm[..., 1] = -rad[:, None] * n[:, :, 0]
    arm[..., 2] = -rad[:, None] * n[:, :, 1]
    return F, arm, np.maximum(p[:, 1:], 0.0).max(axis=1)
