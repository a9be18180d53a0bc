"""A run whose master process dies (a segfault in an FMU loaded without isolation) still ends with a
finished log, a summary.json and a clear error (docs/scenario.md, "When an FMU crashes the master").

``supervise(scenario, out_dir, log, run, on_error)`` forks before any FMU is loaded. The child is the master:
it runs ``run()`` in its own process group, with its own temporary folder (TMPDIR, inherited by the workers
of isolated FMUs, so that whatever a crashed process leaves there is removed with it), ``faulthandler`` writing the Python stack of a fatal signal to
``crash_traceback.txt`` (moved into the output folder after a crash), and a *breadcrumb* in memory shared with the parent: which FMU call is under
way (component, FMI function), the simulation time and the steps done, updated around every call of an
in-process FMU (``watch``) and after every step (``StepMarker``). The parent only waits: it forwards
SIGINT, SIGTERM and SIGHUP to the child (which finishes the run as for Ctrl-C), and when the child dies of a
signal it finishes the log (orchestrator/log/log_repair.py), writes summary.json, removes the child's
temporary folder and the stale lock, and prints an error naming the FMU, the call and the time with the
advice ``isolation: process``; the exit code is 1. Without ``os.fork`` (Windows) ``run()`` runs directly.
"""
from __future__ import annotations

import mmap
import os
import shutil
import signal
import sys
import tempfile
from pathlib import Path
from typing import Callable

from .observers import Observer

FORWARDED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
TRACEBACK_FILE = "crash_traceback.txt"
_FUNCTIONS = ("", "fmi2Instantiate", "fmi2DoStep", "fmi2FreeInstance", "an FMI call", "loading its binary",
              "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
              "fmi2SetReal", "fmi2GetReal", "fmi2SetInteger", "fmi2GetInteger", "fmi2SetBoolean", "fmi2GetBoolean",
              "fmi2SetString", "fmi2GetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate")
_CODES = {name: code for code, name in enumerate(_FUNCTIONS) if name.startswith("fmi2")}
_SLOT_COMPONENT, _SLOT_FUNCTION, _SLOT_TIME, _SLOT_STEPS, _SLOT_WRITER = range(5)
WRITER_WAIT_S = 120.0                       # longest wait for a writer process to finish the log after a crash

_crumb: memoryview | None = None            # 5 doubles in shared memory, in the child of supervise() only


def active() -> bool:
    return _crumb is not None


def _tracked(crumb: memoryview, index: int, code: int, fn):
    def call(*args, **kwargs):
        crumb[_SLOT_COMPONENT], crumb[_SLOT_FUNCTION] = index, code
        try:
            return fn(*args, **kwargs)
        finally:
            crumb[_SLOT_COMPONENT] = -1
    return call


def _tracked_call(crumb: memoryview, index: int, call):
    """The adapter's ``_call(fname, fn, *args)`` with the FMI function's name in the breadcrumb."""
    def tracked(fname, *args):
        crumb[_SLOT_COMPONENT], crumb[_SLOT_FUNCTION] = index, _CODES.get(fname, 4)
        try:
            return call(fname, *args)
        finally:
            crumb[_SLOT_COMPONENT] = -1
    return tracked


def watch(adapter, index: int) -> None:
    """Mark every call of an in-process FMU in the breadcrumb (no-op outside a supervised run, and for
    isolated FMUs, whose crash ends only their worker)."""
    crumb = _crumb
    if crumb is None or not hasattr(adapter, "slave"):
        return
    adapter._call = _tracked_call(crumb, index, adapter._call)
    do_step = adapter.do_step

    def step(t_s, h_s):
        crumb[_SLOT_TIME] = t_s
        crumb[_SLOT_COMPONENT], crumb[_SLOT_FUNCTION] = index, 2
        try:
            return do_step(t_s, h_s)
        finally:
            crumb[_SLOT_COMPONENT] = -1
    step.crumb_index = index       # the fast loop marks the breadcrumb itself around the raw call (fast_loop.py)
    adapter.do_step = step
    adapter.instantiate = _tracked(crumb, index, 1, adapter.instantiate)
    adapter.free = _tracked(crumb, index, 3, adapter.free)


def loading(index: int) -> None:
    """Component ``index`` is being loaded (its shared library opened) in this process."""
    if _crumb is not None:
        _crumb[_SLOT_COMPONENT], _crumb[_SLOT_FUNCTION] = index, 5


def loaded() -> None:
    if _crumb is not None:
        _crumb[_SLOT_COMPONENT] = -1


class StepMarker(Observer):
    """Keeps the breadcrumb's time and step count current, and the log's writer process id (a supervised
    run only)."""

    def __init__(self, logger=None):
        self.logger = logger

    def simulation_initialized(self, ex, t):
        pid = getattr(self.logger, "writer_pid", None)
        if _crumb is not None and pid:
            _crumb[_SLOT_WRITER] = pid

    def step_complete(self, ex, t):
        if _crumb is not None:
            _crumb[_SLOT_TIME], _crumb[_SLOT_STEPS] = t, ex.steps


def observers(logger=None) -> list[Observer]:
    """The observers a supervised run adds (none otherwise); ``logger``: the run's McapLogger, if any."""
    return [StepMarker(logger)] if _crumb is not None else []


def _raise_terminated(signum, frame):
    from ..errors import Terminated

    raise Terminated(signum)


def _forward_to(pid: int):
    def forward(signum, frame):
        try:
            os.kill(pid, signum)
        except ProcessLookupError:          # it has just ended
            pass
    return forward


def _die_with_parent(parent: int) -> None:
    """SIGKILL this process when the parent dies (Linux prctl PR_SET_PDEATHSIG): ``kill -9`` of cosim stops
    the run as it did before the fork."""
    import ctypes

    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:              # the parent died before the prctl
        os._exit(1)


def _child(crumb, tmp: str, run: Callable[[], int], on_error, parent: int) -> None:
    """The master's side of the fork: never returns."""
    global _crumb
    import faulthandler

    code = 1
    try:
        _die_with_parent(parent)
        for s in FORWARDED:                 # until the run installs its own: stop at once, cleanly
            signal.signal(s, signal.default_int_handler if s == signal.SIGINT else _raise_terminated)
        os.setpgid(0, 0)                    # the terminal's Ctrl-C reaches the parent, which forwards it once
        _crumb = crumb
        tempfile.tempdir = tmp
        os.environ["TMPDIR"] = tmp
        trace = open(Path(tmp) / TRACEBACK_FILE, "w")
        faulthandler.enable(file=trace)
        code = run()
    except BaseException as exc:           # noqa: BLE001 — the child must end with the CLI's exit code
        code = _exit_code(on_error, exc)
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except BaseException:          # noqa: BLE001 — a closed pipe must not keep the child alive
                pass
        os._exit(code if isinstance(code, int) else 1)


def _exit_code(on_error, exc: BaseException) -> int:
    try:
        return on_error(exc)
    except BaseException:                  # noqa: BLE001 — a bug: its traceback, exit 1
        import traceback

        traceback.print_exc()
        return 1


def _become_subreaper() -> None:
    """Orphans of the child (its log writer process) become this process's children (Linux
    PR_SET_CHILD_SUBREAPER), so that it can wait for them after a crash."""
    import ctypes

    try:
        ctypes.CDLL(None, use_errno=True).prctl(36, 1, 0, 0, 0)
    except (OSError, AttributeError):
        pass


def _wait_for_writer(pid: int) -> None:
    """Wait (at most WRITER_WAIT_S) for the log writer process of the dead master to finish the file."""
    import time

    deadline = time.monotonic() + WRITER_WAIT_S
    while time.monotonic() < deadline:
        try:
            if os.waitpid(pid, os.WNOHANG)[0] == pid:
                return
        except ChildProcessError:           # not our child (no subreaper): poll for its existence
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                return
        time.sleep(0.02)


def _wait(pid: int) -> int:
    while True:
        try:
            return os.waitpid(pid, 0)[1]
        except InterruptedError:
            continue


def crash_message(scenario, crumb: memoryview, signum: int) -> tuple[str | None, float, str]:
    """(component, time, message) of a master process killed by ``signum``, from the breadcrumb."""
    name = signal.Signals(signum).name if signum in signal.Signals._value2member_map_ else f"signal {signum}"
    index, t, steps = int(crumb[_SLOT_COMPONENT]), float(crumb[_SLOT_TIME]), int(crumb[_SLOT_STEPS])
    at = f"at t = {t:.9g} s (after {steps} steps)" if steps else f"at t = {t:.9g} s, before the first step"
    held = ("The log holds the steps written before the crash" if steps else
            "No step was logged: the log holds only the scenario and this error")
    if 0 <= index < len(scenario.components):
        comp = scenario.components[index].name
        return comp, t, (f"FMU '{comp}' crashed the master process ({name}) in "
                         f"{_FUNCTIONS[int(crumb[_SLOT_FUNCTION])]} {at}; its native code runs inside the master "
                         f"(isolation: none). {held}. Give component '{comp}' `isolation: process` in the "
                         f"scenario, so that a crash ends only its worker and the run stops with this error")
    return None, t, (f"the master process died ({name}) {at}, outside any FMU call. {held}. If an FMU's "
                     f"native code is suspected, give it `isolation: process`")


def scenario_metadata(scenario) -> dict[str, dict[str, str]]:
    """The log's ``scenario`` and ``run`` metadata as far as the parent knows them: written into a log whose
    header never reached the file (a crash before the first step), so that the log tools read it."""
    m = scenario.master
    return {"scenario": {"name": scenario.name, "path": str(scenario.path or ""), "text": scenario.text,
                         "description": scenario.description},
            "run": {"algorithm": m.algorithm, "step_s": repr(m.step_s), "start_time_s": repr(m.start_time_s),
                    "stop_time_s": repr(m.stop_time_s), "decimation": str(scenario.logging.decimation)}}


def _finish_after_crash(scenario, out: Path, log_path: Path | None, crumb, signum: int, tmp: str) -> str:
    from ..log.log_repair import finish_crashed_log
    from .output_folder import LOCK_NAME
    from .run import write_summary

    component, t, message = crash_message(scenario, crumb, signum)
    if crumb[_SLOT_WRITER] > 0:
        _wait_for_writer(int(crumb[_SLOT_WRITER]))
    data = {"scenario": scenario.name, "status": f"error: {message}", "steps": int(crumb[_SLOT_STEPS])}
    try:
        if log_path is not None:
            finish_crashed_log(log_path, t, component, message, data["steps"], scenario_metadata(scenario))
            data["log"] = str(log_path)
        write_summary(data, out / "summary.json")
        if os.path.getsize(Path(tmp) / TRACEBACK_FILE):
            shutil.move(Path(tmp) / TRACEBACK_FILE, out / TRACEBACK_FILE)
            message += f" (the Python stack at the crash is in {out / TRACEBACK_FILE})"
    except OSError as exc:
        message += f" (finishing the log or summary.json failed: {exc.strerror or exc})"
    try:
        os.unlink(out / LOCK_NAME)          # its holder is dead; the kernel released the lock
    except OSError:
        pass
    return message


def supervise(scenario, out: Path, log_path: Path | None, run: Callable[[], int],
              on_error: Callable[[BaseException], int]) -> int:
    """``run()``'s exit code, with the master in a supervised child (see the module docstring)."""
    if not hasattr(os, "fork"):
        return run()
    crumb = memoryview(mmap.mmap(-1, 5 * 8)).cast("d")     # item stores cost ~half of a numpy array's
    for slot, value in enumerate((-1.0, 0.0, scenario.master.start_time_s, 0.0, 0.0)):
        crumb[slot] = value
    _become_subreaper()
    tmp = tempfile.mkdtemp(prefix="cosim_run_")
    sys.stdout.flush()
    sys.stderr.flush()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:
        _child(crumb, tmp, run, on_error, parent)
    previous = {s: signal.signal(s, _forward_to(pid)) for s in FORWARDED}
    try:
        status = _wait(pid)
        if os.WIFSIGNALED(status):
            message = _finish_after_crash(scenario, out, log_path, crumb, os.WTERMSIG(status), tmp)
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        shutil.rmtree(tmp, ignore_errors=True)
    if not os.WIFSIGNALED(status):
        return os.waitstatus_to_exitcode(status)
    print(f"cosim: run failed: {message}", file=sys.stderr)
    return 1
