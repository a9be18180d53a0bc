"""One case of a sweep, as it runs in a worker (a local pool process, a Dask worker, or in-process).

A case travels as a plain dict (``CasePayload``, picklable, no open files): the base scenario's path and
text, the case values (``comp.var`` / ``master.x`` -> value, with their sweep-file lines), and per component
the FMU's SHA-256 plus either a path on a shared file system (local pool) or its bytes (Dask: shipped once
per worker and cached under ``$TMPDIR/dcw-cosim-fmus/<sha256>/``). ``run_case`` loads the scenario, applies
the values, validates it against the FMUs and runs it with ``orchestrator.run``; it never raises for a
failing case: the result dict carries ``status`` ("completed", "error" for a failed run, "invalid" for a
value the FMU does not accept) and the message. Each case runs in a fresh child Python process
(``_run_in_child``) so that its result cannot depend on what ran before it in the same worker. With
``out_dir`` None the run goes to a temporary folder
whose files come back as bytes (``files``), so a Dask worker needs no file system in common with the client.
"""
from __future__ import annotations

import hashlib
import os
import pickle
import re
import sys
import threading
import traceback
from pathlib import Path
from typing import Any

from ..errors import CosimError, Problem, ScenarioError
from ..fmi.fmu_info import FmuInfo
from ..master.run import write_summary
from ..scenario import patterns
from ..scenario.loader import (SETTABLE_START, _close_names, _value_problem, apply_master_overrides,
                              parse_scenario, validate_scenario)
from ..scenario.model import Scenario, Where
from ..scenario.resolve import resolve_fmus
from ..scenario.yaml_lines import is_count
from .case_observers import BackendNote, ImpactNote, ProgressFile
from .code_hash import own_package_folders
from .launch import cached_fmu, client_code_hash, run_case_process, watch_parent, worker_name  # noqa: F401
from .spec import MASTER_KEYS

CasePayload = dict[str, Any]
_RUN_LOCK = threading.Lock()        # one case at a time per process (pythonfmu slaves share the interpreter)


def sha256_file(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _check_values(s: Scenario, infos: dict[str, FmuInfo], payload: CasePayload) -> list[Problem]:
    """Each case value against the FMUs: known component and variable, settable, right type."""
    file = payload.get("sweep_file") or "<sweep>"
    case = payload["case"]
    names = [c.name for c in s.components]
    problems = []
    for key, value in payload["values"].items():
        line = payload.get("value_lines", {}).get(key)
        if EVENT_KEY.match(key):
            problems += _event_problem(s, file, line, case, key, value)
            continue
        if key in MASTER_KEYS:
            if key == "master.algorithm":
                if value not in ("jacobi", "gauss-seidel"):
                    problems.append(Problem(file, line, f"case '{case}': {key} {value!r}: use jacobi or gauss-seidel"))
            elif key == "master.iterations":
                if not is_count(value):
                    problems.append(Problem(file, line, f"case '{case}': {key} must be an integer >= 1, "
                                                        f"got {value!r}"))
            elif not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
                problems.append(Problem(file, line, f"case '{case}': {key} must be a positive number of seconds, "
                                                    f"got {value!r}"))
            continue
        comp, var = key.split(".", 1)
        if comp not in infos:
            problems.append(Problem(file, line, f"case '{case}': '{key}' names no component of the base scenario "
                                                f"(components: {', '.join(names)})"))
            continue
        info = infos[comp]
        matched = ([n for n, _ in patterns.match(var, info.variables)] if patterns.has_wildcard(var)
                   else [var] if var in info.variables else [])
        if not matched:
            close = _close_names(var, info.variables)
            problems.append(Problem(file, line, f"case '{case}': component '{comp}' ({info.model_name}) has no "
                                                f"variable '{var}'" + (f"; did you mean {close}?" if close else "")))
            continue
        for n in matched:
            v = info.variables[n]
            if v.causality not in SETTABLE_START or v.variability == "constant":
                problems.append(Problem(file, line, f"case '{case}': '{comp}.{n}' is a {v.variability} "
                                                    f"{v.causality}; only parameters and inputs can be set"))
                continue
            prob = _value_problem(v, value)
            if prob:
                problems.append(Problem(file, line, f"case '{case}': '{comp}.{n}' {prob}"))
    return problems


EVENT_KEY = re.compile(r"^event\[(\d+)\]\.(time|set|value)$")


def _event_problem(s: Scenario, file, line, case, key, value) -> list[Problem]:
    """An ``event[i].time|set|value`` key: i names one of the base scenario's events (1-based)."""
    i, part = EVENT_KEY.match(key).groups()
    if not 1 <= int(i) <= len(s.events):
        return [Problem(file, line, f"case '{case}': '{key}': the base scenario has {len(s.events)} event(s)")]
    if part == "set" and not (isinstance(value, str) and "." in value):
        return [Problem(file, line, f"case '{case}': '{key}' must be component.variable, got {value!r}")]
    if part == "time" and (isinstance(value, bool) or not isinstance(value, (int, float))):
        return [Problem(file, line, f"case '{case}': '{key}' must be a time in seconds, got {value!r}")]
    return []


def _apply_event(s: Scenario, key: str, value) -> None:
    i, part = EVENT_KEY.match(key).groups()
    ev = s.events[int(i) - 1]
    if part == "time":
        ev.time_s = float(value)
    elif part == "set":
        ev.component, ev.variable = value.split(".", 1)
    else:
        ev.value = value


def prepare_case(payload: CasePayload, fmu_paths: dict[str, Path]) -> tuple[Scenario, dict[str, FmuInfo]]:
    """The case's validated scenario: base scenario + case values, components pointed at ``fmu_paths``.
    Raises ``ScenarioError`` (naming the sweep file and line) when a value does not suit its FMU."""
    s = parse_scenario(payload["scenario_path"], text=payload["scenario_text"])
    for comp in s.components:
        if comp.name in fmu_paths:
            comp.fmu = str(fmu_paths[comp.name])
    infos = resolve_fmus(s, None)
    problems = _check_values(s, infos, payload)
    if problems:
        raise ScenarioError(problems)
    master = {MASTER_KEYS[k]: v for k, v in payload["values"].items() if k in MASTER_KEYS}
    apply_master_overrides(s, stop_time=master.get("stop_time_s"), step=master.get("step_s"),
                           algorithm=master.get("algorithm"))
    if "iterations" in master:
        s.master.iterations = int(master["iterations"])
    file = payload.get("sweep_file") or "<sweep>"
    for key, value in payload["values"].items():
        if EVENT_KEY.match(key):
            _apply_event(s, key, value)
            continue
        if key in MASTER_KEYS:
            continue
        comp, var = key.split(".", 1)
        spec = s.component(comp)
        spec.parameters[var] = value
        spec.parameter_lines[var] = Where(file, payload.get("value_lines", {}).get(key))
    s.events.sort(key=lambda e: e.time_s)
    validate_scenario(s, infos)
    return s, infos


def _check_code(payload: CasePayload) -> str | None:
    """The error when this process's code is not the client's (its source hash differs), else None."""
    want = (payload.get("code") or {}).get("sources")
    have = client_code_hash()
    if want and have != want:
        return (f"the code on worker {worker_name()} differs from the client's (source hash {have[:12]} vs "
                f"{want[:12]}): the case was not run; the worker imports "
                f"{own_package_folders().get('orchestrator')}")
    return None


def _simulate(payload: CasePayload, fmu_paths: dict[str, Path], out: Path, result: dict,
              progress_file: str | None = None) -> None:
    """Load, validate and run the case into ``out``; fills ``result`` (never raises for a failing case):
    status, error, summary, code (source hash) and backend (compiled / numpy, case_observers.py)."""
    from ..api import run

    result["code"] = client_code_hash()
    note = BackendNote()
    observers = [note] + ([ProgressFile(progress_file)] if progress_file else [])
    try:
        try:
            scenario, infos = prepare_case(payload, fmu_paths)
        except ScenarioError as exc:
            result.update(status="invalid", error="; ".join(str(p) for p in exc.problems))
            return
        impact = ImpactNote()
        r = run(scenario, infos, out_dir=out, progress=False, observers=[*observers, impact])
        result.update(status="completed" if r.ok else "error", error=r.error, summary=r.summary)
        if r.ok and r.summary is not None and impact.point is not None:
            _add_impact(r.summary, impact, infos, out)
    except KeyboardInterrupt:
        result.update(status="not run", error="interrupted (Ctrl-C)")
    except CosimError as exc:
        result.update(status="error", error=str(exc))
    except Exception as exc:   # a bug or an FMU that crashed the Python side: report, keep the sweep going
        tb = traceback.format_exception_only(type(exc), exc)[-1].strip()
        result.update(status="error", error=f"unexpected failure in the worker: {tb}")
    summary = result.get("summary") or {}
    result["backend"] = summary.get("backend") or note.backend


def _add_impact(summary: dict, impact: ImpactNote, infos: dict, out: Path) -> None:
    """summary.json gains ``first_impact_point`` (the struck point's name from its FMU's description, e.g.
    ``carbody.side_front_end_right``, else ``cp[k]``) and ``first_impact_speed_m_s`` (case_observers.py)."""
    name = f"cp[{impact.point}]"
    info = infos.get(impact.source)
    var = info.variables.get(f"cp[{impact.point}].x") if info is not None else None
    m = re.search(r"\(([^()]+)\)", getattr(var, "description", "") or "")
    summary["first_impact_point"] = m.group(1) if m else name
    summary["first_impact_speed_m_s"] = impact.speed_m_s
    path = out / "summary.json"
    if path.is_file():
        write_summary(summary, path)


def run_case(payload: CasePayload, blobs: dict[str, bytes] | None = None) -> dict:
    """Run one case (in a fresh child process, launch.py, unless ``payload["isolate"]`` is False); never raises
    for a failing case (see the module docstring)."""
    if payload.get("isolate", True):
        return run_case_process(payload, blobs)
    result = {"case": payload["case"], "fingerprint": payload["fingerprint"], "status": "error", "error": None,
              "summary": None, "files": None, "worker": worker_name()}
    with _RUN_LOCK:
        fmus = {c: Path(f["path"]) for c, f in payload["fmus"].items()}
        _simulate(payload, fmus, Path(payload["out_dir"]), result)
    return result


def _child_main(argv: list[str]) -> int:
    """The case's child process (launch.run_child): watch the parent, check the code, run, write the result."""
    job, res = Path(argv[0]), Path(argv[1])
    spec = pickle.loads(job.read_bytes())
    watch_parent(spec["parent"], spec["cleanup"])
    payload = spec["payload"]
    result: dict = {"worker": worker_name()}
    bad_code = _check_code(payload)
    if bad_code:
        result.update(status="error", error=bad_code, code=client_code_hash())
    else:
        _simulate(payload, {k: Path(v) for k, v in spec["fmus"].items()}, Path(spec["out"]), result,
                  spec["progress"])
    tmp = res.with_suffix(".part")
    tmp.write_bytes(pickle.dumps(result))
    os.replace(tmp, res)
    return 0


if __name__ == "__main__":
    sys.exit(_child_main(sys.argv[1:]))
