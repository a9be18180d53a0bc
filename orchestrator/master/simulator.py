"""One FMU in an execution: its adapter plus the master's preallocated buffers.

- ``real_values``: every Real output (``real_names`` order). They are read in *fetch groups*, each a
  preallocated batch with a period in steps: what the connections, the summary and the log need every step
  is read every step; outputs that only a decimated log needs are read on its steps only; outputs nobody
  needs are not read (``plan_fetch``). Integer/Boolean outputs are read every step.
- ``connected``: the connected inputs per type (only these are ever set by the master, so an FMU can tell a
  connected input from an unconnected one);
- ``input_values``: every declared input as float64, in ``input_names`` order — what the FMU was last given
  (connections, start values, events), for observers;
- String variables apart: ``outputs["String"]`` (read every step) and ``string_input_values`` (what the
  FMU was last given), both numpy object arrays of ``str``, in ``string_output_names`` /
  ``string_input_names`` order; they are not part of ``output_values()`` / ``input_values``.
Every value read is checked: a non-finite Real output stops the run naming FMU, signal and time.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import FmuError
from ..fmi.fmu_adapter import Batch, FmuAdapter, StringBatch

TYPES = ("Real", "Integer", "Boolean")
NON_REAL = ("Integer", "Boolean", "String")     # the output batches besides the Real fetch groups


def _kind(t: str) -> str:
    return "Integer" if t == "Enumeration" else t


class Simulator:
    def __init__(self, adapter: FmuAdapter):
        self.adapter = adapter
        self.name = adapter.name
        info = adapter.info
        outs = [v for v in info.variables.values() if v.causality == "output" and _kind(v.type) in TYPES]
        ins = [v for v in info.variables.values() if v.causality == "input" and _kind(v.type) in TYPES]
        self.output_names = [v.name for v in outs]
        self.input_names = [v.name for v in ins]
        self.output_units = [v.unit or "" for v in outs]
        self.input_units = [v.unit or "" for v in ins]
        self.output_types = {v.name: _kind(v.type) for v in outs}
        self.real_names = [v.name for v in outs if _kind(v.type) == "Real"]
        self.out_index = {n: i for i, n in enumerate(self.real_names)}
        self.real_values = np.zeros(len(self.real_names))
        self.outputs: dict[str, Batch] = {}
        for t in ("Integer", "Boolean"):
            names = [v.name for v in outs if _kind(v.type) == t]
            self.outputs[t] = adapter.batch(names) if names else Batch(adapter, [], t)
        self.string_output_names = [v.name for v in info.variables.values()
                                    if v.causality == "output" and v.type == "String"]
        self.string_input_names = [v.name for v in info.variables.values()
                                   if v.causality == "input" and v.type == "String"]
        self.outputs["String"] = (adapter.batch(self.string_output_names) if self.string_output_names
                                  else StringBatch(adapter, []))
        self.string_input_index = {n: i for i, n in enumerate(self.string_input_names)}
        self.string_input_values = np.array([""] * len(self.string_input_names), dtype=object)
        self._pos_in_all = {t: np.array([self.output_names.index(n) for n in names], dtype=np.intp)
                            for t, names in (("Real", self.real_names),
                                             ("Integer", self.outputs["Integer"].names),
                                             ("Boolean", self.outputs["Boolean"].names))}
        self._only_real = len(self.real_names) == len(self.output_names)
        self._out_all = np.zeros(len(self.output_names))
        self.input_index = {n: i for i, n in enumerate(self.input_names)}
        self.input_values = np.zeros(len(self.input_names))
        self.connected: dict[str, Batch] = {}
        self._connected_log_pos: dict[str, np.ndarray] = {}
        self.step_index = 0          # the communication step whose outputs the next get_outputs reads
        self._non_real = []
        self._inputs_are_connected = False
        self.plan_fetch({n: 1 for n in self.real_names})

    # -- reading outputs --------------------------------------------------------------------------------
    def plan_fetch(self, periods: dict[str, int]) -> None:
        """Read each Real output every ``periods[name]`` steps (all at step 0); names not given are never read."""
        by_period: dict[int, list[str]] = {}
        for n in self.real_names:
            p = periods.get(n)
            if p:
                by_period.setdefault(int(p), []).append(n)
        self.groups = []
        for p in sorted(by_period):
            names = by_period[p]
            self.groups.append((p, self.adapter.batch(names), np.array([self.out_index[n] for n in names], dtype=np.intp)))
        self.fetch_periods = {n: p for p, names in by_period.items() for n in names}
        # every Real output read every step in declaration order: real_values IS that batch's buffer
        self._direct = (len(self.groups) == 1 and self.groups[0][0] == 1 and len(self.groups[0][2]) == len(self.real_names)
                        and isinstance(self.groups[0][1].values, np.ndarray))
        if self._direct:
            values = self.groups[0][1].values
            values[:] = self.real_values
            self.real_values = values
        self._non_real = [self.outputs[t] for t in NON_REAL if self.outputs[t].n]

    def value_of(self, t: str) -> np.ndarray:
        return self.real_values if t == "Real" else self.outputs[t].values

    def names_of(self, t: str) -> list[str]:
        return self.real_names if t == "Real" else self.outputs[t].names

    def get_outputs(self, time_s: float) -> None:
        """Read the outputs due at ``step_index``; a non-finite Real output stops the run."""
        k = self.step_index
        for period, batch, pos in self.groups:
            if k % period == 0:
                vals = batch.get()
                small = getattr(batch, "_buf", None) if batch.n <= 16 else None
                total = sum(small) if small is not None else vals.sum()     # few values: no numpy call
                if not math.isfinite(total):
                    self.check_finite(batch, time_s)
                if not self._direct:
                    self.real_values[pos] = vals
        for b in self._non_real:
            b.get()

    def check_finite(self, batch: Batch, time_s: float) -> None:
        """Stop the run if a value of ``batch`` (just read) is non-finite (their sum was: it may overflow)."""
        vals = batch.values
        if not np.isfinite(vals).all():
            i = int(np.flatnonzero(~np.isfinite(vals))[0])
            raise FmuError(self.name, f"output '{batch.names[i]}' is {vals[i]} (non-finite)", time_s,
                           variable=batch.names[i])

    def output_values(self) -> np.ndarray:
        """All outputs as float64 in ``output_names`` order (a view for all-Real FMUs: copy to keep).
        Outputs not due at the current step hold their last read value."""
        if self._only_real:
            return self.real_values
        self._out_all[self._pos_in_all["Real"]] = self.real_values
        for t in ("Integer", "Boolean"):
            if self.outputs[t].n:
                self._out_all[self._pos_in_all[t]] = self.outputs[t].values
        return self._out_all

    def save_outputs(self):
        return (self.real_values.copy(), {t: b.values.copy() for t, b in self.outputs.items()})

    def restore_outputs(self, saved) -> None:
        real, others = saved
        self.real_values[:] = real
        for t, vals in others.items():
            self.outputs[t].values[:] = vals

    # -- inputs ----------------------------------------------------------------------------------------
    def set_connected_inputs(self, names_by_type: dict[str, list[str]]) -> None:
        for t in TYPES:
            names = names_by_type.get(t, [])
            self.connected[t] = self.adapter.batch(names) if names else Batch(self.adapter, [], t)
            self._connected_log_pos[t] = np.array([self.input_index[n] for n in names], dtype=np.intp)
        names = names_by_type.get("String", [])
        self.connected["String"] = self.adapter.batch(names) if names else StringBatch(self.adapter, [])
        self._connected_log_pos["String"] = np.array([self.string_input_index[n] for n in names], dtype=np.intp)
        # every input is a connected Real, in declaration order: input_values IS that batch's buffer
        real = self.connected["Real"]
        self._inputs_are_connected = (real.n == len(self.input_names) > 0 and real.names == self.input_names
                                      and isinstance(real.values, np.ndarray) and real.values.dtype == np.float64)
        if self._inputs_are_connected:
            real.values[:] = self.input_values
            self.input_values = real.values

    def read_all_inputs(self) -> None:
        """Read every input from the FMU once (start values) into ``input_values``."""
        for t in TYPES:
            names = [n for n in self.input_names if _kind(self.adapter.var(n).type) == t]
            if names:
                b = self.adapter.batch(names)
                b.get()
                self.input_values[[self.input_index[n] for n in names]] = b.values
        if self.string_input_names:
            self.string_input_values[:] = self.adapter.batch(self.string_input_names).get()

    def push_connected(self, t: str = "Real") -> None:
        b = self.connected[t]
        if b.n:
            b.set()
            if t == "Real" and self._inputs_are_connected:
                return                   # input_values is the connected batch's buffer
            given = self.string_input_values if t == "String" else self.input_values
            given[self._connected_log_pos[t]] = b.values


def combine_periods(*requests: dict[str, int]) -> dict[str, int]:
    """Merge per-name step periods: a name needed every a and every b steps is read every gcd(a, b)."""
    out: dict[str, int] = {}
    for req in requests:
        for n, p in req.items():
            out[n] = math.gcd(out[n], int(p)) if n in out else int(p)
    return out
