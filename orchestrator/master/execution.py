"""The execution: owns the FMU instances, the connections and simulation time, and runs the FMI 2.0
sequence (docs/architecture.md):

    instantiate -> setupExperiment -> start values and parameters -> enterInitializationMode
    -> initial exchange (outputs -> inputs, two passes) -> exitInitializationMode -> doStep loop
    -> terminate -> freeInstance

The time grid is t_n = start + n*h (no accumulated drift); fmi2DoStep gets the nominal step h itself, not
t_(n+1) - t_n (which differs from it in the last bits), except for a shorter last step to the stop time and
the sub-steps after fmi2Discard; with ``master.adaptive`` a step may span k grid intervals (adaptive.py). An
``Algorithm`` takes each macro step; ``Manipulator``s change values before a step; ``Observer``s are told about
everything. When a discard can be retried (``_save_states_each_step``: the FMU states are saved before every
step only then) and an FMU returns fmi2Discard, all FMUs are rolled back to the start of the step and the
step is retried with half the size (down to ``min_step``), then the macro step is completed with sub-steps;
an FMU that returns fmi2Discard with fmi2Terminated ends the simulation at its fmi2LastSuccessfulTime.
Otherwise, and on fmi2Error/fmi2Fatal or a non-finite output, the run stops with an ``FmuError`` naming the
FMU, the signal and the time; ``run_scenario()`` records it in the log and the summary.
"""
from __future__ import annotations

import numpy as np

from ..errors import FmuError
from ..fmi.fmu_adapter import FmuAdapter
from ..scenario.model import Scenario
from . import fast_loop
from .adaptive import AdaptiveStep
from .algorithms import Algorithm
from .manipulators import Manipulator
from .observers import Observer
from .rollback import free_state, restore_state, save_state
from .simulator import Simulator, combine_periods
from .transfers import build_transfers, transfer_to


def communication_step(rest_s: float, step_s: float) -> float:
    """The step size handed to fmi2DoStep for the interval ``rest_s`` up to the next grid point: the nominal
    ``step_s`` itself when the interval is one step (it differs from t(n+1) - t(n) in the last bits)."""
    return step_s if abs(rest_s - step_s) <= 1e-9 * step_s else rest_s


class Execution:
    def __init__(self, scenario: Scenario, adapters: list[FmuAdapter], algorithm: Algorithm,
                 observers: list[Observer] = (), manipulators: list[Manipulator] = ()):
        self.scenario = scenario
        self.simulators = [Simulator(a) for a in adapters]
        self.by_name = {s.name: s for s in self.simulators}
        self.algorithm = algorithm
        self.observers = list(observers)
        self.manipulators = list(manipulators)
        self.time_s = scenario.master.start_time_s
        self.steps = 0
        self.rollbacks = 0
        self.stop_requested = False     # set by run()'s Ctrl-C handler; checked between steps
        self.terminated: str | None = None   # why an FMU ended the simulation early (fmi2Terminated)
        m = scenario.master
        self.step_s = m.step_s
        self.min_step_s = m.min_step_s or m.step_s / 64
        self.fixed_step = [s.name for s in self.simulators if not s.adapter.info.can_handle_variable_step]
        self.rollback_enabled = self._save_states_each_step(m.rollback)
        self.last_step_s = m.step_s     # the communication step just taken (observers; /master/step)
        self.adaptive = AdaptiveStep(m.adaptive, self)
        self._transfers = build_transfers(scenario.connections, self.simulators, self.by_name)

    def _save_states_each_step(self, rollback: str) -> bool:
        """Whether every step starts from saved FMU states (for a retry after fmi2Discard): never with
        ``rollback: off``, without state support or with a fixed-step FMU (no smaller retry); with ``auto`` only
        if some FMU could discard without ending the run — a PythonFMU FMU's fmi2Discard always comes with
        fmi2Terminated (tests/test_master_failures.py), which ends the simulation instead."""
        sims = self.simulators
        if rollback == "off" or self.fixed_step or not all(s.adapter.can_get_set_state for s in sims):
            return False
        return rollback == "on" or not all(s.adapter.info.generation_tool.startswith("PythonFMU") for s in sims)

    # -- connections -----------------------------------------------------------------------------------
    def transfer_to(self, sim: Simulator) -> None:
        """Set the connected inputs of ``sim`` from the current outputs of their sources (one set per type)."""
        transfer_to(self._transfers[sim.name], sim)

    # -- manipulation ----------------------------------------------------------------------------------
    def set_variable(self, component: str, variable: str, value) -> None:
        sim = self.by_name[component]
        sim.adapter.set_value(variable, value)
        if variable in sim.input_index:
            sim.input_values[sim.input_index[variable]] = float(value)
        elif variable in sim.string_input_index:
            sim.string_input_values[sim.string_input_index[variable]] = str(value)

    def notify_event(self, t: float, kind: str, data: dict) -> None:
        for o in self.observers:
            o.event(self, t, kind, data)

    def on_fmu_log(self, component, status, category, message):
        for o in self.observers:
            o.log_message(self, self.time_s, component, status, category, message)

    # -- life cycle ------------------------------------------------------------------------------------
    def initialize(self) -> None:
        m = self.scenario.master
        specs = {c.name: c for c in self.scenario.components}
        for sim in self.simulators:
            sim.adapter.instantiate()
        for sim in self.simulators:
            sim.adapter.setup_experiment(m.start_time_s, m.stop_time_s)
            sim.adapter.set_start_values(specs[sim.name].parameters)
        for sim in self.simulators:
            sim.adapter.enter_initialization_mode()
        self._plan_fetch()
        for sim in self.simulators:
            sim.read_all_inputs()
        for _ in range(2):   # initial exchange; two passes settle one level of output->input dependency
            for sim in self.simulators:
                sim.get_outputs(m.start_time_s)
            for sim in self.simulators:
                self.transfer_to(sim)
        for sim in self.simulators:
            sim.adapter.exit_initialization_mode()
        for sim in self.simulators:
            sim.get_outputs(m.start_time_s)
        for sim in self.simulators:
            self.transfer_to(sim)
        self.algorithm.setup(self)
        self.time_s = m.start_time_s
        for o in self.observers:
            o.simulation_initialized(self, self.time_s)
        if m.adaptive is not None and self.adaptive.off_reason:    # the step stays fixed (or unverified): say so
            self.notify_event(self.time_s, "adaptive_step", {"adaptive": self.adaptive.enabled,
                                                             "reason": self.adaptive.off_reason})

    def _plan_fetch(self) -> None:
        """Which Real outputs are read how often: connected ones every step, plus what observers ask for
        (``Observer.output_periods``)."""
        connected: dict[str, dict[str, int]] = {}
        for c in self.scenario.connections:
            connected.setdefault(c.source, {})[c.source_var] = 1
        for comp, periods in self.adaptive.fetch_periods().items():
            connected.setdefault(comp, {}).update(periods)
        for sim in self.simulators:
            requests = [connected.get(sim.name, {})]
            for o in self.observers:
                req = o.output_periods(self, sim) if hasattr(o, "output_periods") else None
                if req:
                    requests.append(req)
            sim.plan_fetch(combine_periods(*requests))

    def _set_step_index(self, k: int) -> None:
        for sim in self.simulators:
            sim.step_index = k

    def macro_step(self, t: float, t_end: float, k: int = 1) -> bool:
        """Advance from t to t_end (one communication step of k grid intervals, or sub-steps after
        fmi2Discard). False: an enlarged step (k > 1) ended in contact and was rolled back (adaptive.py)."""
        h = t_end - t
        verify = k > 1 and self.adaptive.verify
        while t_end - t > 1e-12 * max(1.0, abs(t_end)):
            rest = t_end - t
            if h >= rest * (1 - 1e-9):   # the rest of the macro step
                h = communication_step(rest, k * self.step_s)
            saved = save_state(self.simulators) if (self.rollback_enabled or verify) else None
            self._set_step_index(self.steps + 1)
            try:
                who = self.algorithm.step(self, t, h)
                if who is None:
                    if verify and self.adaptive.stepped_into_contact():
                        restore_state(saved, self.transfer_to)
                        return False
                    t = t_end if t_end - (t + h) <= 1e-12 * max(1.0, abs(t_end)) else t + h
                    self.time_s = t
                    self.steps += 1
                    self.last_step_s = h
                    for o in self.observers:
                        o.step_complete(self, t)
                    continue
                if self._ended_by_fmu(who, t, h):
                    return True
                h = self._retry_after_discard(who, t, h, saved)
            finally:
                if saved is not None:
                    free_state(saved)
        return True

    def _retry_after_discard(self, who: str, t: float, h: float, saved) -> float:
        """fmi2Discard from ``who``: roll back and return the halved step, or raise why that is impossible."""
        if self.fixed_step:
            raise FmuError(who, f"fmi2DoStep(h = {h:.3g} s) returned fmi2Discard and the step cannot be "
                                f"retried with a smaller one: {', '.join(self.fixed_step)} declare "
                                "canHandleVariableCommunicationStepSize=false", t,
                           function="fmi2DoStep", status=2)
        if saved is None or not self.rollback_enabled:
            cannot = [s.name for s in self.simulators if not s.adapter.can_get_set_state]
            why = ("rollback is off (master.rollback)" if self.scenario.master.rollback == "off" else
                   "not every FMU can get/set its state: " + ", ".join(cannot) if cannot else
                   "the states were not saved (master.rollback: auto saves them only when a discard can be "
                   "retried; use master.rollback: on)")
            raise FmuError(who, f"fmi2DoStep(h = {h:.3g} s) returned fmi2Discard and the step cannot be "
                                f"retried: {why}", t, function="fmi2DoStep", status=2)
        restore_state(saved, self.transfer_to)
        self.rollbacks += 1
        if h / 2 < self.min_step_s * (1 - 1e-9):
            raise FmuError(who, f"fmi2DoStep returned fmi2Discard down to the smallest step "
                                f"{h:.3g} s (master.min_step = {self.min_step_s:.3g} s)", t,
                           function="fmi2DoStep", status=2)
        self.notify_event(t, "rollback", {"component": who, "failed_step": h, "retry_step": h / 2})
        return h / 2

    def _ended_by_fmu(self, who: str, t: float, h: float) -> bool:
        """fmi2Discard with fmi2Terminated: the simulation ends at the FMU's fmi2LastSuccessfulTime (FMI 2.0
        §4.2.3), not retried. The log keeps the communication points up to t (the last one every FMU reached)."""
        t_last = self.by_name[who].adapter.terminated_at()
        if t_last is None:
            return False
        t_last = min(max(t_last, t), t + h)
        self.terminated = (f"'{who}' at t = {t_last:.9g} s (fmi2Discard with fmi2Terminated; "
                           f"fmi2LastSuccessfulTime)")
        self.time_s = t_last
        self.notify_event(t_last, "terminated", {"component": who, "last_successful_time": t_last})
        return True

    def run_steps(self) -> None:
        """The communication steps on the grid t_n = start + n·h; k grid intervals at once when the adaptive
        rule allows (orchestrator/master/adaptive.py), else one; Jacobi steps without rollback or adaptive
        step in the fast loop (orchestrator/master/fast_loop.py)."""
        m = self.scenario.master
        t0, h, stop = m.start_time_s, self.step_s, m.stop_time_s
        n_steps = int(np.ceil((stop - t0) / h - 1e-9))
        n = 0
        if fast_loop.eligible(self) and n_steps > 1:      # all but the last step (it may be shorter)
            n = fast_loop.run(self, 0, n_steps - 1)
            if self.terminated is not None:
                return
        while n < n_steps:
            if self.stop_requested:
                raise KeyboardInterrupt
            t = t0 + n * h
            for mp in self.manipulators:
                mp.before_step(self, t)
            k = self.adaptive.multiple(h, self._k_limit(n, n_steps, t), n)
            while k > 1 and not self.macro_step(t, min(t0 + (n + k) * h, stop), k):
                self.adaptive.contact_before(n + k)   # it ended in contact: re-taken with half the step
                k //= 2
            if k == 1:
                self.macro_step(t, min(t0 + (n + 1) * h, stop))
            self.adaptive.count(k)
            if self.terminated is not None:
                return
            n += k

    def _k_limit(self, n: int, n_steps: int, t: float) -> int:
        """The most grid intervals the next step may span: up to the stop time and the next scenario event."""
        limit = n_steps - n
        if self.adaptive.enabled:
            m = self.scenario.master
            for mp in self.manipulators:
                t_next = mp.next_time(t) if hasattr(mp, "next_time") else None
                if t_next is not None:
                    n_event = int(np.ceil((t_next - m.start_time_s) / self.step_s - 1e-9))
                    if n_event > n:
                        limit = min(limit, n_event - n)
        return limit

    def finish(self, status: str, error: str | None) -> None:
        for o in self.observers:
            try:
                o.simulation_finished(self, self.time_s, status, error)
            except Exception:     # one failing observer must not keep the others from closing
                pass

    def close(self) -> None:
        """terminate + freeInstance for every FMU that is still alive; errors here are ignored."""
        for sim in self.simulators:
            try:
                sim.adapter.terminate()
            except Exception:
                pass
        for sim in self.simulators:
            try:
                sim.adapter.free()
            except Exception:
                pass
