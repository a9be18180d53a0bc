"""Track geometry: straight, clothoid transition and circular curve with a linear cant ramp.

Global frame (docs/architecture.md): Z up, X along the tangent at the start of the section (arc length
s = 0), origin on the centreline there, top-of-rail plane of the centreline at Z = 0. The curve turns left
for `curve_sign = +1` (centre at (0, +R) for a full curve), right for -1. The cant raises the outer rail;
the track frame is T(s) = Rz(psi(s)) Rx(phi_t(s)) with phi_t = -curve_sign * asin(h(s)/cant_base) rotating
about the centreline, so y (to the left) lies in the canted plane of the rail tops.

The centreline is tabulated once on a uniform grid (heading and position integrated exactly for piecewise
linear curvature with 2-point Gauss per cell) and evaluated between nodes by the same quadrature, so every
query is a few vectorised numpy operations.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .errors import ParameterError

_G1 = 0.5 - 0.5 / np.sqrt(3.0)
_G2 = 0.5 + 0.5 / np.sqrt(3.0)


@dataclass
class TrackParameters:
    """Track layout. Lengths in m, cant in m (elevation of the outer rail)."""

    curve_radius_m: float = 5500.0
    cant_m: float = 0.095
    curve_sign: float = 1.0  # +1 left-hand curve (outer rail = right rail), -1 right-hand curve
    straight_length_m: float = 0.0  # tangent track before the transition (0 = start in the curve)
    transition_length_m: float = 0.0  # clothoid with linear cant ramp
    gauge_m: float = 1.435
    cant_base_m: float = 1.5  # distance of the rail contact points used for the cant angle
    length_m: float = 20000.0  # tabulated extent beyond s = 0
    grid_step_m: float = 1.0

    _UNITS = {
        "curve_radius_m": ("m", "radius of the circular curve (inf or 0 = straight track)"),
        "cant_m": ("m", "cant (superelevation of the outer rail) in the circular curve"),
        "curve_sign": ("1", "+1 left-hand curve, -1 right-hand curve"),
        "straight_length_m": ("m", "tangent track before the transition"),
        "transition_length_m": ("m", "clothoid transition and linear cant ramp length"),
        "gauge_m": ("m", "track gauge"),
        "cant_base_m": ("m", "lateral base of the cant angle, sin(phi) = cant / base"),
        "length_m": ("m", "tabulated track length beyond s = 0"),
        "grid_step_m": ("m", "tabulation step of the centreline"),
    }

    def flat(self) -> list[tuple[str, float, str, str]]:
        """[(name, value, unit, description)] with names 'track.<field>'."""
        return [
            (f"track.{f.name}", float(getattr(self, f.name)), *self._UNITS[f.name])
            for f in fields(self)
        ]

    def set_value(self, name: str, value: float) -> None:
        key = name.removeprefix("track.")
        if key not in self._UNITS:
            raise ParameterError(f"unknown track parameter '{name}'; known: {sorted(self._UNITS)}")
        setattr(self, key, float(value))

    def validate(self) -> None:
        if not (self.curve_radius_m == 0 or abs(self.curve_radius_m) >= 10.0):
            raise ParameterError(f"track.curve_radius_m = {self.curve_radius_m}: use >= 10 m, or 0/inf for straight")
        if abs(self.cant_m) >= self.cant_base_m:
            raise ParameterError(f"track.cant_m = {self.cant_m} must be smaller than cant_base_m")
        for n in ("straight_length_m", "transition_length_m", "length_m"):
            if getattr(self, n) < 0:
                raise ParameterError(f"track.{n} = {getattr(self, n)} must be >= 0")
        if self.grid_step_m <= 0 or self.gauge_m <= 0:
            raise ParameterError("track.grid_step_m and track.gauge_m must be > 0")


class Track:
    """Centreline, heading, curvature, cant and track frames as vectorised functions of arc length s."""

    S_BEFORE_M = 200.0  # tabulated length before s = 0 (same geometry as the first section)

    def __init__(self, params: TrackParameters | None = None):
        self.params = params or TrackParameters()
        self.params.validate()
        p = self.params
        R = p.curve_radius_m
        self.kappa_curve_1_m = 0.0 if (R == 0 or not np.isfinite(R)) else p.curve_sign / R
        self.s0_m = p.straight_length_m
        self.s1_m = p.straight_length_m + p.transition_length_m
        self.phi_curve_rad = -np.sign(p.curve_sign) * np.arcsin(p.cant_m / p.cant_base_m)
        self._build_grid()

    # ---- piecewise-linear layout functions -------------------------------------------------------
    def _ramp(self, s):
        s = np.maximum(np.asarray(s, dtype=float), 0.0)  # before s = 0: the geometry of s = 0
        if self.s1_m <= self.s0_m:
            return (s >= self.s0_m).astype(float)
        return np.clip((s - self.s0_m) / (self.s1_m - self.s0_m), 0.0, 1.0)

    def curvature_1_m(self, s) -> np.ndarray:
        """Centreline curvature (1/m, + = turning left)."""
        return self.kappa_curve_1_m * self._ramp(s)

    def cant_angle_rad(self, s) -> np.ndarray:
        """Roll angle of the track frame about its tangent (negative for a left curve: right rail high)."""
        return self.phi_curve_rad * self._ramp(s)

    def _build_grid(self):
        p = self.params
        ds = p.grid_step_m
        n = int(np.ceil((p.length_m + self.S_BEFORE_M) / ds)) + 2
        s = -self.S_BEFORE_M + ds * np.arange(n)
        # exact integration of heading for piecewise-linear curvature: nodes at the layout breakpoints are
        # not needed because the curvature is evaluated at the Gauss points of each cell.
        k0 = self.curvature_1_m(s[:-1])
        k1 = self.curvature_1_m(s[1:])
        kg1 = self.curvature_1_m(s[:-1] + _G1 * ds)
        kg2 = self.curvature_1_m(s[:-1] + _G2 * ds)
        dpsi = 0.5 * ds * (kg1 + kg2)
        i0 = int(round(self.S_BEFORE_M / ds))
        psi = np.concatenate([[0.0], np.cumsum(dpsi)])
        psi -= psi[i0]
        # position increments: 2-point Gauss on cos/sin of the (quadratic) heading in the cell
        dkds = (k1 - k0) / ds
        pg1 = psi[:-1] + k0 * _G1 * ds + 0.5 * dkds * (_G1 * ds) ** 2
        pg2 = psi[:-1] + k0 * _G2 * ds + 0.5 * dkds * (_G2 * ds) ** 2
        dx = 0.5 * ds * (np.cos(pg1) + np.cos(pg2))
        dy = 0.5 * ds * (np.sin(pg1) + np.sin(pg2))
        x = np.concatenate([[0.0], np.cumsum(dx)])
        y = np.concatenate([[0.0], np.cumsum(dy)])
        x -= x[i0]
        y -= y[i0]
        if self.s0_m == 0.0 and self.s1_m == 0.0 and self.kappa_curve_1_m != 0.0:
            # full curve: use the closed form (round-off free over kilometres)
            Rs = 1.0 / self.kappa_curve_1_m
            psi = s * self.kappa_curve_1_m
            x = Rs * np.sin(psi)
            y = Rs * (1.0 - np.cos(psi))
        self._s = s
        self._ds = ds
        self._psi = psi
        self._x = x
        self._y = y
        self._k = np.concatenate([k0, [k1[-1]]])
        self._dk = np.concatenate([dkds, [0.0]])

    # ---- queries ----------------------------------------------------------------------------------
    def _cell(self, s):
        s = np.asarray(s, dtype=float)
        i = np.clip(((s - self._s[0]) / self._ds).astype(np.intp), 0, self._s.size - 2)
        return i, s - self._s[i]

    def centreline(self, s):
        """(x_m, y_m, heading_rad, curvature_1_m) of the centreline at arc length s (array)."""
        i, d = self._cell(s)
        k = self._k[i]
        dk = self._dk[i]
        psi_i = self._psi[i]
        a1 = _G1 * d
        a2 = _G2 * d
        p1 = psi_i + k * a1 + 0.5 * dk * a1 * a1
        p2 = psi_i + k * a2 + 0.5 * dk * a2 * a2
        x = self._x[i] + 0.5 * d * (np.cos(p1) + np.cos(p2))
        y = self._y[i] + 0.5 * d * (np.sin(p1) + np.sin(p2))
        psi = psi_i + k * d + 0.5 * dk * d * d
        return x, y, psi, k + dk * d

    def heading_at_rad(self, s: float) -> float:
        """heading_rad at one arc length s (m), in Python floats (the same formula; for per-step outputs)."""
        i = min(max(int((s - self._s[0]) / self._ds), 0), self._s.size - 2)
        d = s - float(self._s[i])
        return float(self._psi[i]) + float(self._k[i]) * d + 0.5 * float(self._dk[i]) * d * d

    def heading_rad(self, s):
        return self.centreline(s)[2]

    def frames(self, s):
        """Origins (n,3) and rotation matrices T (n,3,3) (track frame -> global) at arc lengths s (n,)."""
        x, y, psi, _ = self.centreline(s)
        phi = self.cant_angle_rad(s)
        cps, sps = np.cos(psi), np.sin(psi)
        cph, sph = np.cos(phi), np.sin(phi)
        n = np.size(s)
        T = np.empty((n, 3, 3))
        T[:, 0, 0] = cps
        T[:, 1, 0] = sps
        T[:, 2, 0] = 0.0
        T[:, 0, 1] = -sps * cph
        T[:, 1, 1] = cps * cph
        T[:, 2, 1] = sph
        T[:, 0, 2] = sps * sph
        T[:, 1, 2] = -cps * sph
        T[:, 2, 2] = cph
        origin = np.stack([x, y, np.zeros_like(x)], axis=-1)
        return origin, T

    def project(self, points_m: np.ndarray, s_guess: np.ndarray, iterations: int = 2) -> np.ndarray:
        """Arc length of the centreline point nearest (in plan view) to each point (n,3)."""
        s = np.array(s_guess, dtype=float)
        px = points_m[:, 0]
        py = points_m[:, 1]
        for _ in range(iterations):
            x, y, psi, k = self.centreline(s)
            c, sn = np.cos(psi), np.sin(psi)
            ex = px - x
            ey = py - y
            along = ex * c + ey * sn
            lat = -ex * sn + ey * c
            s = s + along / (1.0 - k * lat)
        return s

    @property
    def curve_radius_m(self) -> float:
        return float(abs(1.0 / self.kappa_curve_1_m)) if self.kappa_curve_1_m else float("inf")

    @property
    def curve_center_m(self) -> tuple[float, float]:
        """(x_C, y_C) of the circular curve's centre, global frame (the wall is an arc about it)."""
        if not self.kappa_curve_1_m:
            return (float("nan"), float("nan"))
        x, y, psi, _ = self.centreline(np.array([self.s1_m]))
        Rs = 1.0 / self.kappa_curve_1_m
        return (float(x[0] - Rs * np.sin(psi[0])), float(y[0] + Rs * np.cos(psi[0])))
