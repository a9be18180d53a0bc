"""A thin typed layer over fmpy's ``FMU2Slave`` for the master (stable interface, used by replay and
external-FMU tools too).

    fmu = FmuAdapter("wall", "build/fmus/Wall.fmu", on_log=callback)
    fmu.instantiate(); fmu.setup_experiment(0.0, 5.0)
    fmu.set_start_values({"distance": 2.2})
    fmu.enter_initialization_mode()
    outs = fmu.real_batch(["impact_force", "M_tot"])   # preallocated ctypes arrays, numpy view
    outs.get(); outs.values                             # -> np.ndarray, filled in place
    ins = fmu.real_batch(["cp[1].x"]); ins.values[:] = ...; ins.set()
    fmu.exit_initialization_mode()
    status = fmu.do_step(t, h)                          # OK or DISCARD; errors raise FmuError
    fmu.terminated_at()                                 # after DISCARD: end time if the FMU ends the run
    s = fmu.get_state(); fmu.set_state(s); fmu.free_state(s)
    fmu.terminate(); fmu.free()

Batches call ``fmi2GetReal``/``fmi2SetReal`` (and the Integer/Boolean twins) on the instance with prebuilt
value-reference and value arrays: no allocation per call; they and ``do_step`` call the library's ctypes
functions directly (``raw``: fmpy's prototypes, without its Python wrapper) and check the status here; String batches (``StringBatch``) hold ``str``. Every FMI status is checked in one place
(``_call``): fmi2Discard is returned by ``do_step`` only, fmi2Error/fmi2Fatal raise ``FmuError`` naming the
component, the function, the simulation time and the FMU's last log message. After fmi2Fatal no further
call is made on the instance (FMI 2.0 §2.1.3).
"""
from __future__ import annotations

import ctypes
import os
import shutil
import tempfile
from collections import deque
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..errors import CosimError, FmuError
from .archive import safe_extract
from .fmu_info import FmuInfo, VariableLookup, VarInfo

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)
STATUS_NAMES = ["ok", "warning", "discard", "error", "fatal", "pending"]

LogCallback = Callable[[str, int, str, str], None]   # (component, status, category, message)


def fmi2DoStep(fn, component, t_s: float, h_s: float) -> int:
    """The library's fmi2DoStep (a frame of this name, so that a crash's Python traceback names the call)."""
    return fn(component, t_s, h_s, 0)


class Batch:
    """Values of a fixed list of variables of one type, in preallocated ctypes memory.

    ``values`` is a numpy view on the ctypes value array (float64 for Real, int32 for Integer/Boolean):
    ``get()`` fills it from the FMU, ``set()`` writes it to the FMU.
    """

    _CTYPES = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}
    _FUNCS = {"Real": ("fmi2GetReal", "fmi2SetReal"), "Integer": ("fmi2GetInteger", "fmi2SetInteger"),
              "Boolean": ("fmi2GetBoolean", "fmi2SetBoolean")}

    def __init__(self, adapter: "FmuAdapter", variables: Sequence[VarInfo], type_: str):
        self.adapter = adapter
        self.type = type_
        self.names = [v.name for v in variables]
        self.variables = list(variables)
        n = len(variables)
        self.n = n
        self._vr = (ctypes.c_uint * max(n, 1))(*[v.value_reference for v in variables])
        self._buf = (self._CTYPES[type_] * max(n, 1))()
        self.values = np.ctypeslib.as_array(self._buf)[:n]
        get_name, set_name = self._FUNCS[type_]
        self._get_name, self._set_name = get_name, set_name
        # an empty batch is never called (the master builds them for process-isolated FMUs too)
        self._get_raw = adapter.raw(get_name) if n else None
        self._set_raw = adapter.raw(set_name) if n else None

    def get(self) -> np.ndarray:
        if self.n:
            a = self.adapter
            if a.dead:
                a.refuse(self._get_name)
            status = self._get_raw(a.slave.component, self._vr, self.n, self._buf)
            if status > WARNING:
                a.raise_status(self._get_name, status)
        return self.values

    def set(self) -> None:
        if self.n:
            a = self.adapter
            if a.dead:
                a.refuse(self._set_name)
            status = self._set_raw(a.slave.component, self._vr, self.n, self._buf)
            if status > WARNING:
                a.raise_status(self._set_name, status)


class StringBatch:
    """Values of a fixed list of String variables: ``values`` is a numpy object array of ``str`` (so that
    connections move them with the same fancy indexing as numbers); get/set call fmi2GetString/fmi2SetString
    (UTF-8). The strings an FMU returns are copied at once: FMI 2.0 §2.1.7 keeps them valid only until the
    next call on the instance."""

    type = "String"

    def __init__(self, adapter, variables: Sequence[VarInfo]):
        self.adapter = adapter
        self.variables = list(variables)
        self.names = [v.name for v in variables]
        self.n = len(variables)
        self._vr = (ctypes.c_uint * max(self.n, 1))(*[v.value_reference for v in variables])
        self._buf = (ctypes.c_char_p * max(self.n, 1))()
        self.values = np.array([""] * self.n, dtype=object)

    def get(self) -> np.ndarray:
        if self.n:
            a = self.adapter
            a._call("fmi2GetString", a.slave.fmi2GetString, self._vr, self.n, self._buf)
            for i in range(self.n):
                self.values[i] = (self._buf[i] or b"").decode("utf-8", "replace")
        return self.values

    def set(self) -> None:
        if self.n:
            a = self.adapter
            buf = (ctypes.c_char_p * self.n)(*[str(v).encode("utf-8") for v in self.values])
            a._call("fmi2SetString", a.slave.fmi2SetString, self._vr, self.n, buf)


class FmuAdapter(VariableLookup):
    """One FMU instance (FMI 2.0 co-simulation) named ``name`` in the scenario."""

    def __init__(self, name: str, path: str | Path, info: FmuInfo | None = None,
                 on_log: LogCallback | None = None, logging_on: bool = False):
        from fmpy.fmi2 import FMU2Slave

        self._open(name, path, info, on_log, logging_on)     # dead: after fmi2Fatal, no more calls
        self.recent_log: deque = deque(maxlen=20)
        self.instantiated = False
        if self.info.binary_problem:
            raise FmuError(name, f"{self.path} {self.info.binary_problem}")
        self._unzip = tempfile.mkdtemp(prefix=f"cosim_{name}_")
        cwd = os.getcwd()
        try:
            safe_extract(self.path, self._unzip)
            self.slave = FMU2Slave(guid=self.info.guid, unzipDirectory=self._unzip,
                                   modelIdentifier=self.info.model_identifier, instanceName=name)
        except CosimError:
            shutil.rmtree(self._unzip, ignore_errors=True)
            raise
        except Exception as exc:      # fmpy turns the loader's OSError into a plain Exception
            os.chdir(cwd)             # and stays in the library's folder, which is removed now
            shutil.rmtree(self._unzip, ignore_errors=True)
            why = str(exc).replace(self._unzip + "/", "")
            raise FmuError(name, f"{self.path}: its binary for this platform cannot be loaded ({why})") from None
        self._callbacks = self._make_callbacks()
        self._do_step_raw = self.raw("fmi2DoStep")

    # -- FMI status, in one place -------------------------------------------------------------------
    def _call(self, fname: str, fn, *args):
        from fmpy.fmi1 import FMICallException

        if self.dead:
            self.refuse(fname)
        try:
            return fn(self.slave.component, *args)
        except FMICallException as exc:
            status = exc.status
        self.raise_status(fname, status)

    def raw(self, fname: str):
        """The library's ctypes function ``fname`` (argument types set by fmpy); status checked by the caller."""
        return self.slave._functions[fname]

    def refuse(self, fname: str):
        raise FmuError(self.name, f"{fname} not called: the FMU returned fmi2Fatal before", self.time_s)

    def raise_status(self, fname: str, status: int):
        """The FmuError for a call that returned ``status`` (above fmi2Warning); after fmi2Fatal the FMU is dead."""
        if status == FATAL:
            self.dead = True
        word = STATUS_NAMES[status] if 0 <= status < 6 else str(status)
        raise FmuError(self.name, f"{fname} returned fmi2{word.capitalize()}{self._last_words()}", self.time_s,
                       function=fname, status=status)

    def _last_words(self) -> str:
        """The FMU's last error-level log message (or its last message), for error texts."""
        if not self.recent_log:
            return ""
        log = list(self.recent_log)
        pick = ([m for m in log if m[0] == ERROR] or [m for m in log if m[0] == FATAL] or log)[-1]
        return f"; FMU says: {pick[2]}"

    def _make_callbacks(self):
        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                               fmi2CallbackLoggerTYPE)

        def logger(env, instance, status, category, message):
            text = (message or b"").decode("utf-8", "replace")
            cat = (category or b"").decode("utf-8", "replace")
            self.recent_log.append((int(status), cat, text))
            if self.on_log is not None:
                self.on_log(self.name, int(status), cat, text)

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._logger_ref = cb.logger
        return cb

    # -- life cycle ----------------------------------------------------------------------------------
    def instantiate(self) -> None:
        try:
            self.slave.instantiate(callbacks=self._callbacks, loggingOn=self.logging_on)
        except Exception as exc:
            raise FmuError(self.name, f"fmi2Instantiate failed ({exc}){self._last_words()}") from None
        self.instantiated = True

    def setup_experiment(self, start_s: float, stop_s: float | None = None, tolerance: float | None = None):
        self.time_s = start_s
        self._call("fmi2SetupExperiment", self.slave.fmi2SetupExperiment, tolerance is not None,
                   tolerance or 0.0, start_s, stop_s is not None, stop_s or 0.0)

    def enter_initialization_mode(self):
        self._call("fmi2EnterInitializationMode", self.slave.fmi2EnterInitializationMode)

    def exit_initialization_mode(self):
        self._call("fmi2ExitInitializationMode", self.slave.fmi2ExitInitializationMode)

    def do_step(self, t_s: float, h_s: float) -> int:
        """fmi2DoStep; returns OK (also for fmi2Warning) or DISCARD. Error/Fatal raise FmuError."""
        self.time_s = t_s
        if self.dead:
            raise FmuError(self.name, "fmi2DoStep not called: the FMU returned fmi2Fatal before", t_s)
        status = fmi2DoStep(self._do_step_raw, self.slave.component, t_s, h_s)
        if status > WARNING:
            return self.step_failed(status, t_s, h_s)
        self.time_s = t_s + h_s
        return OK

    def step_failed(self, status: int, t_s: float, h_s: float) -> int:
        """fmi2DoStep returned ``status`` (above fmi2Warning): DISCARD is returned, Error/Fatal raise FmuError."""
        if status == DISCARD:
            return DISCARD
        if status == FATAL:
            self.dead = True
        word = STATUS_NAMES[status] if 0 <= status < 6 else str(status)
        raise FmuError(self.name, f"fmi2DoStep(t = {t_s:.9g} s, h = {h_s:.3g} s) returned "
                                  f"fmi2{word.capitalize()}{self._last_words()}", t_s, function="fmi2DoStep",
                       status=status)

    def terminated_at(self) -> float | None:
        """After fmi2Discard: the FMU's fmi2LastSuccessfulTime if it asks to end the simulation
        (fmi2GetBooleanStatus(fmi2Terminated) is true, FMI 2.0 §4.2.3), else None. An FMU that does not
        answer the inquiry (fmi2Discard for an unsupported status kind) does not ask to end."""
        from fmpy.fmi1 import FMICallException
        from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

        if self.dead:
            return None
        try:
            if not self.slave.getBooleanStatus(fmi2Terminated):
                return None
        except FMICallException:
            return None
        try:
            return float(self.slave.getRealStatus(fmi2LastSuccessfulTime))
        except FMICallException:
            return self.time_s

    def terminate(self):
        if self.instantiated and not self.dead:
            self._call("fmi2Terminate", self.slave.fmi2Terminate)

    def free(self):
        """fmi2FreeInstance (skipped after fmi2Fatal), unload the library, remove the extracted files.

        A pythonfmu FMU gets its exported ``finalizePythonInterpreter()`` called before the unload (each
        adapter has its own copy of the library, so no other instance uses it). Reason: pythonfmu 0.7.0
        releases its static ``shared_ptr<PyState>`` twice when the library is finalised (on dlclose, and at
        process exit even if never unloaded): the static destructor frees the block, then the library's
        ``__attribute__((destructor))`` (that same function) decrements the refcount inside the freed block —
        a use-after-free write (valgrind) that intermittently corrupts the heap and aborts the process at
        exit ("free(): corrupted unsorted chunks" / "corrupted double-linked list"; PythonFMU issues #228,
        #229). Calling it first empties the pointer, so both later releases are no-ops (Python is already
        initialised by the importer, so PyState never finalises the interpreter). Keeping the library
        loaded does not help (the destructor still runs at exit), so unloading stays as for other FMUs."""
        try:
            if self.instantiated and not self.dead:
                self.slave.fmi2FreeInstance(self.slave.component)
                self.instantiated = False
                if self.info.generation_tool.startswith("PythonFMU"):
                    fin = getattr(self.slave.dll, "finalizePythonInterpreter", None)
                    if fin is not None:
                        fin.restype = None
                        fin.argtypes = []
                        fin()
            if not self.dead:
                self.slave.freeLibrary()
        finally:
            shutil.rmtree(self._unzip, ignore_errors=True)

    # -- values ----------------------------------------------------------------------------------------
    def batch(self, names: Sequence[str]) -> Batch | StringBatch:
        """A batch over ``names``, which must all have the same type (Real, Integer, Boolean or String)."""
        vs, type_ = self.batch_vars(names)
        return StringBatch(self, vs) if type_ == "String" else Batch(self, vs, type_)

    def real_batch(self, names: Sequence[str]) -> Batch:
        return self.batch(names) if names else Batch(self, [], "Real")

    def set_value(self, name: str, value) -> None:
        """Set one variable (start value, parameter or event); String supported here only."""
        v = self.var(name)
        if v.type == "String":
            buf = (ctypes.c_char_p * 1)(str(value).encode("utf-8"))
            vr = (ctypes.c_uint * 1)(v.value_reference)
            self._call("fmi2SetString", self.slave.fmi2SetString, vr, 1, buf)
            return
        b = self.batch([name])
        b.values[0] = float(value) if b.type == "Real" else int(value)
        b.set()

    def get_value(self, name: str):
        v = self.var(name)
        if v.type == "String":
            buf = (ctypes.c_char_p * 1)()
            vr = (ctypes.c_uint * 1)(v.value_reference)
            self._call("fmi2GetString", self.slave.fmi2GetString, vr, 1, buf)
            return (buf[0] or b"").decode("utf-8")
        b = self.batch([name])
        b.get()
        return float(b.values[0]) if b.type == "Real" else (bool(b.values[0]) if b.type == "Boolean"
                                                              else int(b.values[0]))

    def set_start_values(self, values: dict) -> None:
        for name, value in values.items():
            self.set_value(name, value)

    # -- state (rollback) ------------------------------------------------------------------------------
    @property
    def can_get_set_state(self) -> bool:
        return self.info.can_get_set_state

    def get_state(self):
        state = ctypes.c_void_p()
        self._call("fmi2GetFMUstate", self.slave.fmi2GetFMUstate, ctypes.byref(state))
        return state

    def set_state(self, state) -> None:
        self._call("fmi2SetFMUstate", self.slave.fmi2SetFMUstate, state)

    def free_state(self, state) -> None:
        if state is not None and state.value and not self.dead:
            self._call("fmi2FreeFMUstate", self.slave.fmi2FreeFMUstate, ctypes.byref(state))
