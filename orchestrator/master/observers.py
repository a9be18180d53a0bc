"""Observers: they watch an execution and never change it (libcosim's observer interface).

An observer implements any of these hooks; the execution calls them in the order the observers were given:

    simulation_initialized(ex, t)            after initialization mode; values at the start time
    step_complete(ex, t)                     after every communication step (sub-steps after a rollback too)
    event(ex, t, kind, data)                 events: "set" (a manipulator changed a value), "rollback", ...
    log_message(ex, t, component, status, category, message)   FMU log callback
    simulation_finished(ex, t, status, error)   status "completed" | "terminated by FMU" | "error" | "interrupted"
    output_periods(ex, sim) -> {output name: period in steps}   which Real outputs it reads, how often
                                             (the master reads only what someone needs; default: none)

``ex`` gives ``ex.simulators`` (each with ``name``, ``output_names``, ``output_values()``, ``input_names``,
``input_values``, ``adapter.info``) and ``ex.scenario``.
"""
from __future__ import annotations

import sys
import time


class Observer:
    def output_periods(self, ex, sim) -> dict[str, int]:
        return {}

    def simulation_initialized(self, ex, t: float) -> None:
        pass

    def step_complete(self, ex, t: float) -> None:
        pass

    def steps_needed(self, ex) -> bool:
        """Whether ``step_complete`` does anything in this run (asked once, after ``simulation_initialized``):
        the fast loop leaves out an observer that answers False."""
        return True

    def event(self, ex, t: float, kind: str, data: dict) -> None:
        pass

    def log_message(self, ex, t: float, component: str, status: int, category: str, message: str) -> None:
        pass

    def simulation_finished(self, ex, t: float, status: str, error: str | None) -> None:
        pass


class ProgressObserver(Observer):
    """Progress on stderr: simulation time, wall time, the time remaining (ETA: wall time so far times the
    simulated span left over the span done) and the real-time factor. On a terminal a one-line bar redrawn at
    most 5 times/s with ``\r``; otherwise (a file, a pipe, CI) a plain line every ``line_interval_s`` seconds
    of wall time and one at the end, so that a log file gets no carriage returns."""

    def __init__(self, stream=None, interval_s: float = 0.2, width: int = 30, line_interval_s: float = 10.0,
                 tty: bool | None = None):
        self.stream = stream or sys.stderr
        self.tty = tty if tty is not None else bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval_s = interval_s if self.tty else line_interval_s
        self.width = width
        self._last = 0.0
        self._t0 = 0.0
        self._wall0 = 0.0

    def simulation_initialized(self, ex, t):
        self._t0 = t
        self._wall0 = time.perf_counter()
        self._last = self._wall0
        self._stop = ex.scenario.master.stop_time_s

    @staticmethod
    def _clock(seconds: float) -> str:
        s = int(round(seconds))
        return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"

    def _line(self, t: float) -> str:
        span = max(self._stop - self._t0, 1e-300)
        frac = min(max((t - self._t0) / span, 0.0), 1.0)
        wall = time.perf_counter() - self._wall0
        rtf = wall / max(t - self._t0, 1e-300)
        eta = self._clock(wall * (1.0 - frac) / frac) if frac > 0 else "?"
        text = (f"{frac * 100:5.1f}%  t = {t:9.4f} s  wall {wall:7.1f} s  ETA {eta}  "
                f"({rtf:6.2f} s per simulated s)")
        return f"[{'#' * int(frac * self.width):<{self.width}}] {text}" if self.tty else f"progress {text.strip()}"

    def _draw(self, t, final=False):
        if self.tty:
            self.stream.write("\r" + self._line(t) + ("\n" if final else ""))
        else:
            self.stream.write(self._line(t) + "\n")
        self.stream.flush()

    def step_complete(self, ex, t):
        now = time.perf_counter()
        if now - self._last >= self.interval_s:
            self._last = now
            self._draw(t)

    def simulation_finished(self, ex, t, status, error):
        self._draw(t, final=True)
