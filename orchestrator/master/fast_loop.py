"""The master's fast path: the Jacobi steps of a run with nothing that needs a step to be taken back (no
rollback state save, no adaptive step) in one Python loop with everything looked up once
(docs/architecture.md, "Master").

The loop does what ``Execution.macro_step`` and ``Jacobi.step`` do, with the same checks and the same
errors, but calls the FMUs' library functions directly with their preallocated buffers:

- fmi2DoStep of every FMU (a status above fmi2Warning goes to ``FmuAdapter.step_failed``; fmi2Discard to
  the execution's ``_ended_by_fmu`` / ``_retry_after_discard``, as in ``macro_step``);
- the outputs of a *plain* FMU (every Real output read every step into ``real_values``, no Integer or
  Boolean outputs): one fmi2GetReal, the finite check on the sum of the values (few values: Python's ``sum``
  over a float64 memoryview of the ctypes buffer, four times faster than over the ctypes array itself; a
  non-finite sum is checked value by value: ``Simulator.check_finite``, the run stops at that step with the
  same error); other FMUs through ``Simulator.get_outputs``;
- the connections into an FMU whose inputs are all connected Reals fed without scale or offset from plain
  FMUs: element copies between the ctypes buffers (through float64 memoryviews of them: the same bytes) by
  index pairs made once, then one fmi2SetReal; other FMUs through ``transfer_to``;
- ``step_complete`` of the observers that define it; manipulators before every step (the scenario's
  events only when it has some);
- in a supervised run (``cosim run``: master/crash_guard.py) the breadcrumb is written here around each
  raw call (component, FMI function, and the time before fmi2DoStep) instead of through the adapter's
  wrapped ``do_step``, so that a crash in any of the loop's calls is named as on the general path; the
  guard's ``StepMarker`` (the last observer) is done here too: its two slots (time, steps done) after the
  other observers, without the method call.

The step's times (t0 + n·h, the end min(t_(n+1), stop), the step size of ``communication_step``, the time
snapped to the step's end) are the same floating-point operations as in ``macro_step``, written inline.

The last step of the run (it may be shorter) is left to ``macro_step``.
"""
from __future__ import annotations

import math

from ..fmi.fmu_adapter import DISCARD, WARNING, Batch, FmuAdapter, fmi2DoStep
from . import crash_guard
from .algorithms import Jacobi
from .manipulators import ScenarioEvents
from .observers import Observer
from .transfers import transfer_to


_COMPONENT, _FUNCTION, _TIME, _STEPS = (crash_guard._SLOT_COMPONENT, crash_guard._SLOT_FUNCTION, crash_guard._SLOT_TIME,
                                       crash_guard._SLOT_STEPS)
_DO_STEP, _GET_REAL, _SET_REAL = (crash_guard._CODES[f] for f in ("fmi2DoStep", "fmi2GetReal", "fmi2SetReal"))


def eligible(ex) -> bool:
    """Whether ``ex`` can run its steps in the fast loop."""
    return (type(ex.algorithm) is Jacobi and ex.algorithm.in_process and not ex.rollback_enabled
            and not ex.adaptive.enabled)


def _native(sim) -> bool:
    return type(sim.adapter) is FmuAdapter and sim.adapter.slave is not None


def _plain(sim) -> bool:
    g = sim.groups
    return bool(_native(sim) and not sim._non_real and len(g) == 1 and g[0][0] == 1 and type(g[0][1]) is Batch
                and 0 < g[0][1].n <= 16)


def _crumb_index(sim) -> int | None:
    """The component's index in the crash guard's breadcrumb when its ``do_step`` is the guard's wrapper, -1
    when it is not wrapped, None when it is wrapped otherwise."""
    wrapped = vars(sim.adapter).get("do_step")
    return -1 if wrapped is None else getattr(wrapped, "crumb_index", None)


def _crumb_of(sim) -> int:
    index = _crumb_index(sim)
    return -1 if index is None else index


def _stepper(sim):
    """(adapter, fmi2DoStep function or None for adapter.do_step, component, name, breadcrumb index). An
    adapter whose ``do_step`` is wrapped by anything but the crash guard is stepped through it."""
    a, index = sim.adapter, _crumb_index(sim)
    if _native(sim) and index is not None:
        return (a, a._do_step_raw, a.slave.component, sim.name, index)
    return (a, None, None, sim.name, -1)


def _reader(sim):
    """(adapter, fmi2GetReal, component, value references, n, buffer, batch, sim, copies, breadcrumb index,
    the buffer as a float64 memoryview) of a plain FMU (``copies``: (position in real_values, position in the
    buffer) when real_values is not the buffer); for any other (None, ..., sim, None, 0, None): its
    ``get_outputs``."""
    if not _plain(sim):
        return (None, None, None, None, 0, None, None, sim, None, 0, None)
    _, b, pos = sim.groups[0]
    copies = None if sim._direct else [(int(p), i) for i, p in enumerate(pos)]
    return (sim.adapter, b._get_raw, sim.adapter.slave.component, b._vr, b.n, b._buf, b, sim, copies,
            _crumb_of(sim), _doubles(b._buf))


def _copier(ex, sim, plain: dict):
    """(pairs, fmi2SetReal, component, value references, n, buffer, adapter, breadcrumb index, the buffer as a
    float64 memoryview) for the inputs of ``sim`` when they are all connected Reals fed 1:1 from plain FMUs
    (``plain``: name -> {position in real_values: position in its read buffer}; ``pairs``: (destination,
    source buffer's view, source position): memoryview element copies, the same bytes as the ctypes arrays'
    and cheaper); for any other (None, ..., (transfers, sim), None): ``transfer_to``."""
    items, types = ex._transfers[sim.name]
    real = sim.connected["Real"]
    slow = (None, None, None, None, 0, None, None, (ex._transfers[sim.name], sim), None)
    if not items or types != ("Real",) or not sim._inputs_are_connected or not _native(sim) \
            or type(real) is not Batch:
        return slow
    pairs = []
    for tr in items:
        where = plain.get(tr.src.name)
        if tr.type != "Real" or not tr.identity or where is None:
            return slow
        src = _doubles(tr.src.groups[0][1]._buf)
        pairs.extend((int(d), src, where[int(s)]) for d, s in zip(tr.dst_idx, tr.src_idx))
    return (pairs, real._set_raw, sim.adapter.slave.component, real._vr, real.n, real._buf, sim.adapter,
            _crumb_of(sim), _doubles(real._buf))


def _doubles(buf) -> memoryview:
    """A ctypes float64 array as a float64 memoryview (the same memory)."""
    return memoryview(buf).cast("B").cast("d")


def _plan(ex):
    """What the loop calls, looked up once: steppers, readers, FMUs read through ``get_outputs``, copiers,
    the ``step_complete`` of the observers that need it (``steps_needed``), the manipulators, and whether the crash guard's ``StepMarker`` is the
    last observer with a ``step_complete`` (its two breadcrumb slots are then written by the loop itself, at
    the same place: after the other observers)."""
    sims = ex.simulators
    readers = [_reader(s) for s in sims]
    plain = {r[7].name: {int(p): i for i, p in enumerate(r[7].groups[0][2])} for r in readers if r[0] is not None}
    stepping = [o for o in ex.observers
                if type(o).step_complete is not Observer.step_complete and o.steps_needed(ex)]
    marker = bool(stepping) and type(stepping[-1]) is crash_guard.StepMarker and crash_guard._crumb is not None
    watchers = [o.step_complete for o in (stepping[:-1] if marker else stepping)]
    manipulators = [mp for mp in ex.manipulators if not (type(mp) is ScenarioEvents and not mp.pending)]
    return ([_stepper(s) for s in sims], readers, [r[7] for r in readers if r[0] is None],
            [_copier(ex, s, plain) for s in sims], watchers, manipulators, marker)


def _ended_by_fmu(ex, name: str, t: float, hh: float) -> bool:
    """After fmi2Discard: True when the FMU ended the simulation, else the error of a discarded step (no state
    was saved to retry from: ``_retry_after_discard`` raises)."""
    if ex._ended_by_fmu(name, t, hh):
        return True
    ex._retry_after_discard(name, t, hh, None)
    return False


def _grid(ex) -> tuple[float, float, float, float]:
    """(start time, step, stop time [s], the tolerance of ``communication_step``: 1e-9 of the step)."""
    m = ex.scenario.master
    return m.start_time_s, ex.step_s, m.stop_time_s, 1e-9 * ex.step_s


def _count(ex, done: int) -> None:
    if done:
        ex.adaptive.steps_taken[1] = ex.adaptive.steps_taken.get(1, 0) + done


def run(ex, n0: int, n_last: int) -> int:
    """Steps n0 .. n_last - 1 of the grid (not the run's last one); returns the next step number (less than
    n_last when an FMU ended the simulation: ``ex.terminated``). The step's times as ``macro_step`` computes
    them (t0 + n·h, min(t_(n+1), stop), ``communication_step``, the snap to the step's end), inline."""
    t0, h, stop, tol_h = _grid(ex)
    steppers, readers, slow_read, copiers, watchers, manipulators, marker = _plan(ex)
    crumb, isfinite = crash_guard._crumb, math.isfinite      # the breadcrumb of a supervised run, else None
    steps0, ended, t_next = ex.steps, 0, t0 + n0 * h
    try:
        for n in range(n0, n_last):
            if ex.stop_requested:
                raise KeyboardInterrupt
            t = t_next                 # t0 + n * h
            for mp in manipulators:
                mp.before_step(ex, t)
            t_next = t0 + (n + 1) * h
            t_end = stop if stop < t_next else t_next
            hh = h if -tol_h <= t_end - t - h <= tol_h else t_end - t       # communication_step
            for s in slow_read:
                s.step_index = ex.steps + 1
            t_read = t + hh
            for adapter, do, comp, name, index in steppers:
                if do is None:
                    status = adapter.do_step(t, hh)
                else:
                    adapter.time_s = t
                    if crumb is not None:
                        crumb[_TIME], crumb[_COMPONENT], crumb[_FUNCTION] = t, index, _DO_STEP
                    status = fmi2DoStep(do, comp, t, hh)
                    if crumb is not None:
                        crumb[_COMPONENT] = -1
                    if status > WARNING:
                        status = adapter.step_failed(status, t, hh)      # raises unless fmi2Discard
                    else:
                        adapter.time_s = t_read
                if status == DISCARD and _ended_by_fmu(ex, name, t, hh):
                    ended = 1
                    return n + 1
            for adapter, get, comp, vr, k, buf, batch, sim, copies, index, values in readers:
                if adapter is None:
                    sim.get_outputs(t_read)
                    continue
                if crumb is not None:
                    crumb[_COMPONENT], crumb[_FUNCTION] = index, _GET_REAL
                status = get(comp, vr, k, buf)
                if crumb is not None:
                    crumb[_COMPONENT] = -1
                if status > WARNING:
                    adapter.raise_status(batch._get_name, status)
                if not isfinite(sum(values)):
                    sim.check_finite(batch, t_read)
                if copies is not None:
                    rv = sim.real_values
                    for p, i in copies:
                        rv[p] = buf[i]
            for pairs, put, comp, vr, k, buf, adapter, rest, view in copiers:
                if pairs is None:
                    transfer_to(*rest)
                    continue
                for d, src, i in pairs:
                    view[d] = src[i]
                if crumb is not None:
                    crumb[_COMPONENT], crumb[_FUNCTION] = rest, _SET_REAL
                status = put(comp, vr, k, buf)
                if crumb is not None:
                    crumb[_COMPONENT] = -1
                if status > WARNING:
                    adapter.raise_status("fmi2SetReal", status)
            a = t_end if t_end >= 0.0 else -t_end
            t = t_end if t_end - t_read <= 1e-12 * (a if a > 1.0 else 1.0) else t_read
            ex.time_s, ex.last_step_s = t, hh
            ex.steps += 1
            for cb in watchers:
                cb(ex, t)
            if marker:
                crumb[_TIME], crumb[_STEPS] = t, ex.steps
        return n_last
    finally:
        _count(ex, ex.steps - steps0 + ended)
