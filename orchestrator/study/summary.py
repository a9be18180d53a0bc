"""The run summary (``summary.json`` and the printed table), one computation live or from the log.

Every run gets the generic fields: scenario, status ("completed" or the error), sim_time_s, wall_time_s,
real_time_factor (simulated seconds per wall-clock second), steps, rollbacks, algorithm, step_s, backend
(``model.backend_in_use`` of the FMUs that declare it, e.g. "vehicle: compiled") and the log file (added by
the master). The DCW figures are added only where their signals exist (docs/interface.md):

- with a wall (a component with the output ``impact_force``): peak_impact_force_N (largest Σ F_N),
  peak_M_tot_Nm (largest |M_tot|, Eq. 13), peak_M_star_Nm_per_m (largest |M*|, M* = max over the base of
  |M_y|), first_impact_time_s (first sample with impact_force > 0) and first_impact_xw_m (``cp[i].xw`` of the
  first point with ``cp[i].contact`` > 0.5 at that sample), struck (whether any sample had impact_force > 0);
  and, given the wall's length L, left_wall_end_t_s / left_wall_end_xw_m / left_wall_end_point: the first
  sample at which a point that has been in contact lies beyond an end of the wall (x_w > L or x_w < 0), the end
  it passed (L or 0) and the point's index (None while every such point is on the wall);
- with a vehicle (outputs ``wheel[j].derailed``): derailed (any flag > 0.5).

:class:`DcwFigures` computes them from blocks of samples; the observer feeds it every communication step
(derailed every DERAILED_PERIOD steps) and :func:`figures_from_log` feeds it the logged steps (the decimated
ones, so a decimated log's peaks can be lower than summary.json's).
"""
from __future__ import annotations

import math
import re
import time

import numpy as np

from ..master.observers import Observer

_CP = re.compile(r"^cp\[(\d+)\]\.(contact|xw)$")
_DERAILED = re.compile(r"^wheel\[\d+\]\.derailed$")
WALL_FORCE = "impact_force"
BACKEND = "model.backend_in_use"       # String variable naming the compiled/numpy backend an FMU runs
WALL_FIELDS = ("peak_impact_force_N", "peak_M_tot_Nm", "peak_M_star_Nm_per_m", "first_impact_time_s",
               "first_impact_xw_m", "struck")


def wall_columns(names) -> list[str] | None:
    """The wall signals the figures read, in :class:`DcwFigures` block order: impact_force, M_tot and M_star
    where present, then ``cp[i].contact`` and ``cp[i].xw`` of every point that has both; None without a wall."""
    names = set(names)
    if WALL_FORCE not in names:
        return None
    cps: dict[int, set] = {}
    for n in names:
        if m := _CP.match(n):
            cps.setdefault(int(m.group(1)), set()).add(m.group(2))
    pts = sorted(k for k, kinds in cps.items() if kinds == {"contact", "xw"})
    return ([WALL_FORCE, *[n for n in ("M_tot", "M_star") if n in names]]
            + [f"cp[{k}].contact" for k in pts] + [f"cp[{k}].xw" for k in pts])


def derailed_columns(names) -> list[str]:
    return [n for n in names if _DERAILED.match(n)]


class DcwFigures:
    """Running DCW figures over blocks of samples of the columns :func:`wall_columns` names."""

    def __init__(self, columns: list[str] | None, has_vehicle: bool, wall_length_m: float | None = None):
        self.columns = columns
        self.has_vehicle = has_vehicle
        self.wall_length_m = wall_length_m
        self.left_end = None                      # (t, end x_w, point index)
        self._touched = None
        self.peak_F = 0.0
        self.peak_M = {"M_tot": 0.0, "M_star": 0.0}
        self.first_t = self.first_xw = None
        self.derailed = False
        if columns is not None:
            n_cp = sum(c.endswith(".contact") for c in columns)
            self._col = {c: columns.index(c) for c in ("M_tot", "M_star") if c in columns}
            self._contact = slice(len(columns) - 2 * n_cp, len(columns) - n_cp)
            self._xw = slice(len(columns) - n_cp, len(columns))

    def add(self, t, block) -> None:
        """Samples at times ``t`` (n,), ``block`` (n, len(columns)) in column order."""
        if self.columns is None or len(t) == 0:
            return
        block = np.asarray(block, dtype=float)
        F = block[:, 0]
        self.peak_F = max(self.peak_F, float(F.max()))
        for name, j in self._col.items():
            self.peak_M[name] = max(self.peak_M[name], float(np.abs(block[:, j]).max()))
        if self.first_t is None:
            hit = np.flatnonzero(F > 0)
            if hit.size:
                row = block[hit[0]]
                self.first_t = float(t[hit[0]])
                on = np.flatnonzero(row[self._contact] > 0.5)
                if on.size:
                    self.first_xw = float(row[self._xw][on[0]])
        if self.wall_length_m is not None and self.left_end is None:
            self._left_end(t, block)

    def _left_end(self, t, block) -> None:
        """First sample where a point that has touched the wall is beyond one of its ends."""
        on = block[:, self._contact] > 0.5
        xw = block[:, self._xw]
        touched = np.logical_or.accumulate(on, axis=0)
        if self._touched is not None:
            touched |= self._touched
        self._touched = touched[-1].copy()
        L = float(self.wall_length_m)
        off = touched & ((xw > L) | (xw < 0.0))
        rows = np.flatnonzero(off.any(axis=1))
        if rows.size:
            r = int(rows[0])
            j = int(np.flatnonzero(off[r])[0])
            pts = [int(_CP.match(c).group(1)) for c in self.columns[self._contact]]
            self.left_end = (float(t[r]), L if xw[r, j] > L else 0.0, pts[j])

    def add_derailed(self, flags) -> None:
        """Sampled ``wheel[j].derailed`` values (any shape)."""
        self.derailed = self.derailed or bool((np.asarray(flags) > 0.5).any())

    def figures(self) -> dict:
        out = {}
        if self.columns is not None:
            out.update(zip(WALL_FIELDS, (self.peak_F, self.peak_M["M_tot"] if "M_tot" in self._col else None,
                                         self.peak_M["M_star"] if "M_star" in self._col else None,
                                         self.first_t, self.first_xw, self.first_t is not None)))
        if self.columns is not None and self.wall_length_m is not None:
            le = self.left_end or (None, None, None)
            out.update(left_wall_end_t_s=le[0], left_wall_end_xw_m=le[1], left_wall_end_point=le[2])
        if self.has_vehicle:
            out["derailed"] = self.derailed
        return out


def figures_from_log(log) -> dict:
    """The DCW figures of a log's signals (``orchestrator.log.reader.LogData``), over its logged steps. Only
    the columns the figures read are taken from the file (``LogData.table`` streams them as float64 arrays)."""
    wall = log.find_component_with(WALL_FORCE)
    columns = None if wall is None else wall_columns(
        [n for t in log.component_topics(wall) for n in log.names_of(t)])
    derail = [(c, derailed_columns([n for t in log.component_topics(c) for n in log.names_of(t)]))
              for c in log.components]
    length = log.parameters(wall).get("length") if wall is not None else None
    fig = DcwFigures(columns, any(cols for _, cols in derail), length)
    if columns is not None:
        fig.add(*log.table(wall, columns))
    for comp, cols in derail:
        if cols:
            fig.add_derailed(log.table(comp, cols)[1])
    return fig.figures()


class SummaryObserver(Observer):
    """Fills ``data`` (summary.json) when the simulation finishes; the figures through :class:`DcwFigures`."""

    DERAILED_PERIOD = 10
    BLOCK_ROWS = 512

    def __init__(self):
        self.data: dict = {}
        self._wall0 = None
        self._t0 = 0.0

    def output_periods(self, ex, sim) -> dict[str, int]:
        """Every step: the wall columns; wheel[j].derailed every DERAILED_PERIOD steps (a flag that stays set;
        reading it makes the vehicle compute all its outputs)."""
        want = dict.fromkeys(wall_columns(sim.real_names) or (), 1)
        want.update(dict.fromkeys(derailed_columns(sim.real_names), self.DERAILED_PERIOD))
        return want

    def simulation_initialized(self, ex, t):
        self._wall0 = time.perf_counter()
        self._t0 = t
        self._wall_sim, columns, self._length = None, None, None
        for sim in ex.simulators:
            columns = wall_columns(sim.real_names)
            if columns is not None:
                self._wall_sim = sim
                self._idx = np.array([sim.out_index[n] for n in columns], dtype=np.intp)
                self._buf = np.empty((self.BLOCK_ROWS, len(columns)))
                self._tbuf = np.empty(self.BLOCK_ROWS)
                self._n = 0
                self._length = (sim.adapter.get_value("length") if "length" in sim.adapter.info.variables
                                else None)
                break
        self._derail = [(s, np.array([s.out_index[n] for n in derailed_columns(s.real_names)], dtype=np.intp))
                        for s in ex.simulators]
        self._derail = [(s, ix) for s, ix in self._derail if ix.size]
        self._fig = DcwFigures(columns, bool(self._derail), self._length)
        # the backend each FMU that declares one runs (Vehicle.fmu: compiled kernels or numpy)
        self._backend = ", ".join(f"{s.name}: {s.adapter.get_value(BACKEND)}" for s in ex.simulators
                                  if BACKEND in s.adapter.info.variables) or None
        self.step_complete(ex, t)

    def _flush(self):
        if self._wall_sim is not None and self._n:
            self._fig.add(self._tbuf[:self._n], self._buf[:self._n])
            self._n = 0

    def steps_needed(self, ex) -> bool:
        """A wall to follow or derailment flags to watch (step_complete does nothing else)."""
        return self._wall_sim is not None or bool(self._derail)

    def step_complete(self, ex, t):
        if self._wall_sim is not None:
            self._buf[self._n] = self._wall_sim.real_values[self._idx]
            self._tbuf[self._n] = t
            self._n += 1
            if self._n == self.BLOCK_ROWS:
                self._flush()
        if not self._fig.derailed and ex.steps % self.DERAILED_PERIOD == 0:
            for sim, ix in self._derail:
                self._fig.add_derailed(sim.real_values[ix])

    def simulation_finished(self, ex, t, status, error):
        wall = time.perf_counter() - self._wall0 if self._wall0 is not None else 0.0
        sim_t = float(t - self._t0)
        figures = {}
        if self._wall0 is not None:
            self._flush()
            figures = self._fig.figures()
        self.data = {
            "scenario": ex.scenario.name,
            "status": "completed" if status == "completed" else f"{status}: {error}",
            **figures,
            "sim_time_s": sim_t,
            "wall_time_s": wall,
            "real_time_factor": (sim_t / wall) if wall > 0 else None,
            "steps": ex.steps,
            "rollbacks": ex.rollbacks,
            "algorithm": ex.scenario.master.algorithm,
            "step_s": ex.scenario.master.step_s,
        }
        if getattr(self, "_backend", None):
            self.data["backend"] = self._backend


_LABELS = [
    ("status", "status", None), ("peak_impact_force_N", "peak impact force", "kN"),
    ("peak_M_tot_Nm", "peak M_tot (Eq. 13)", "kN·m"), ("peak_M_star_Nm_per_m", "peak M*", "kN·m/m"),
    ("first_impact_time_s", "first impact time", "s"), ("first_impact_xw_m", "first impact x_w", "m"),
    ("struck", "wall struck", None), ("derailed", "derailed", None), ("sim_time_s", "simulated time", "s"),
    ("wall_time_s", "wall time", "s"),
    ("real_time_factor", "real-time factor (sim s / wall s)", None), ("steps", "communication steps", None),
    ("rollbacks", "rollbacks", None), ("backend", "backend", None), ("log", "log", None),
]


def format_table(data: dict) -> str:
    """The fields of ``data`` that it has, one labelled line each (forces in kN, moments in kN·m)."""
    rows = []
    for key, label, unit in _LABELS:
        if key not in data:
            continue
        v = data[key]
        if v is None:
            s = "-"
        elif isinstance(v, bool):
            s = "yes" if v else "no"
        elif isinstance(v, float):
            if unit in ("kN", "kN·m", "kN·m/m"):
                s = f"{v / 1e3:.1f} {unit}"
            elif unit:
                s = f"{v:.4g} {unit}"
            else:
                s = f"{v:.4g}" if math.isfinite(v) else str(v)
        else:
            s = str(v) + (f" {unit}" if unit else "")
        rows.append((label, s))
    width = max((len(r[0]) for r in rows), default=0)
    lines = [f"  {label:<{width}}  {value}" for label, value in rows]
    if data.get("left_wall_end_xw_m") is not None:
        label = "left the wall's end"
        lines.append(f"  {label:<{width}}  at x_w = {data['left_wall_end_xw_m']:.4g} m "
                     f"(cp[{data['left_wall_end_point']}], t = {data['left_wall_end_t_s']:.4g} s)")
    if any(k in data for k in ("peak_M_tot_Nm", "peak_M_star_Nm_per_m")):
        lines += [f"  {line}" for line in DEFINITIONS]
    return "\n".join(lines)


DEFINITIONS = (
    "M_tot (Eq. 13): the wall's base bending moment M_y(x, 0) integrated along the whole wall, kN·m;",
    "M*: the largest |M_y| at a base node, a moment per metre of wall, kN·m/m; both positive when the wall",
    "bends away from the track, peaks the largest absolute values over the run; impact force = Σ F_N.",
)
