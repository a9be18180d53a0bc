"""Sanity guards of a DCW study run: states no real vehicle reaches stop the run with an error that points at
the connections (docs/scenario.md, "Sanity guards"). ``orchestrator.run`` registers ``SanityGuard``.

Two checks, on the wall component's signals of the interface contract (docs/interface.md), every step:

- **Through the wall.** A control point *in contact* (``cp[i].contact``) whose penetration
  ``cp[i].penetration`` (δ̄ of Eq. 8) exceeds the wall's ``thickness``: the contact force (Eq. 9) grows as
  δ̄^1.5 and pushes the point back, so a point can only get that deep when the force it receives pushes it
  *into* the wall — a force connection of the wrong sign, or positions in another frame. (A point that
  passes over the top and comes down behind the wall is not in contact there; it is not stopped.)
- **Runaway speed.** The speed |v| of any control point (the wall's inputs ``cp[i].vx/vy/vz``) above
  ``SPEED_FACTOR`` = 10 times the largest point speed at the start, and at least 10 times the speed of a
  free fall from ``FALL_HEIGHT_M`` = 5 m (9.9 m/s: above any point of a rail vehicle), so that a run
  starting at rest has a bound too. A derailing vehicle only loses kinetic energy (rail, ground and wall
  take it); 10 times the speed is 100 times the kinetic energy per unit mass, which only an energy source
  can give — in a co-simulation, a coupling that feeds energy in (a wrong sign). The factor is a wide
  margin, not a fit: the smoke and reference runs reach 1.017 and 1.019 times their initial largest point
  speed, and 2.4 and 3.6 mm of penetration in contact against the 0.3 m thick wall.
"""
from __future__ import annotations

import math
import re

import numpy as np

from ..errors import SanityError
from ..master.observers import Observer

SPEED_FACTOR = 10.0
FALL_HEIGHT_M = 5.0
G_M_S2 = 9.80665
_CP = re.compile(r"^cp\[(\d+)\]\.(contact|penetration|vx|vy|vz)$")
_ADVICE = ("this state cannot happen in a real vehicle: check the connections for a sign or frame error (the "
           "wall's cp[*].F* are forces ON the vehicle and must reach it with scale +1; positions and speeds "
           "cp[*].x/y/z/v* in the global frame of docs/interface.md)")


def _points(names: list[str], fields: tuple[str, ...]) -> tuple[list[int], dict[str, np.ndarray]]:
    """Control point numbers that have every field, and per field the positions of their signals."""
    found: dict[int, dict[str, int]] = {}
    for pos, n in enumerate(names):
        m = _CP.match(n)
        if m and m.group(2) in fields:
            found.setdefault(int(m.group(1)), {})[m.group(2)] = pos
    pts = sorted(k for k, v in found.items() if len(v) == len(fields))
    return pts, {f: np.array([found[k][f] for k in pts], dtype=np.intp) for f in fields}


class SanityGuard(Observer):
    """Stops the run (``SanityError``) when a control point gets through the wall or its speed runs away."""

    def __init__(self):
        self._wall = None

    def output_periods(self, ex, sim) -> dict[str, int]:
        return {n: 1 for n in sim.real_names if (m := _CP.match(n)) and m.group(2) in ("contact", "penetration")}

    def simulation_initialized(self, ex, t):
        for sim in ex.simulators:
            if "thickness" not in sim.adapter.info.variables:
                continue
            pts, out = _points(sim.real_names, ("contact", "penetration"))
            vpts, vin = _points(sim.input_names, ("vx", "vy", "vz"))
            if pts or vpts:
                self._wall, self._thickness_m = sim, float(sim.adapter.get_value("thickness"))
                self._pts, self._ic, self._ipen = pts, out.get("contact"), out.get("penetration")
                self._vpts, self._iv = vpts, np.stack([vin["vx"], vin["vy"], vin["vz"]]) if vpts else None
                break
        if self._wall is not None and self._iv is not None:
            v0 = self._speeds().max(initial=0.0)
            self._speed_bound = SPEED_FACTOR * max(v0, math.sqrt(2.0 * G_M_S2 * FALL_HEIGHT_M))

    def _speeds(self) -> np.ndarray:
        v = self._wall.input_values[self._iv]
        return np.sqrt((v * v).sum(axis=0))

    def steps_needed(self, ex) -> bool:
        """A wall with control points to check (step_complete returns at once without one)."""
        return self._wall is not None

    def step_complete(self, ex, t):
        w = self._wall
        if w is None:
            return
        if self._pts:
            vals = w.real_values
            deep = (vals[self._ic] > 0.5) & (vals[self._ipen] > self._thickness_m)
            if deep.any():
                k = int(np.flatnonzero(deep)[0])
                raise SanityError(w.name, f"cp[{self._pts[k]}].penetration",
                                  f"control point {self._pts[k]} is {vals[self._ipen[k]]:.3g} m into the wall at "
                                  f"t = {t:.9g} s while in contact, more than the wall's thickness "
                                  f"{self._thickness_m:g} m; {_ADVICE}")
        if self._iv is not None:
            speeds = self._speeds()
            k = int(np.argmax(speeds))
            if speeds[k] > self._speed_bound:
                raise SanityError(w.name, f"cp[{self._vpts[k]}].v",
                                  f"control point {self._vpts[k]} moves at {speeds[k]:.3g} m/s at t = {t:.9g} s, "
                                  f"more than {SPEED_FACTOR:g} times the largest point speed at the start (bound "
                                  f"{self._speed_bound:.3g} m/s); {_ADVICE}")
