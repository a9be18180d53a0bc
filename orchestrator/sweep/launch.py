"""Start one sweep case in a child process of its own and watch it until it ends (local pool and Dask).

Only the standard library and code_hash.py (itself standard library only) are used here, so that Dask can
send these functions to a worker *by value* (dask_backend.py): what runs on a worker is the client's code,
whatever ``orchestrator`` the worker may have on its own path.

- ``run_case_process(payload, blobs, code)`` runs the case: FMUs from shipped bytes (content-addressed cache
  ``$TMPDIR/dcw-cosim-fmus/<sha256>/``) or local paths; with ``code`` (the zip of the client's packages) the
  child imports the client's code from ``$TMPDIR/dcw-cosim-code/<sha256>/`` ahead of anything else; the child
  starts in an empty temporary folder (``dcw-case-*``), so ``python -m`` cannot pick up a checkout there.
- The child is the leader of a new process group. ``poll(progress)`` is called every ``POLL_S`` seconds with
  the case's progress (0..1, written by the child); when it returns True (Ctrl-C on the client) the whole group
  is killed. Any exception in the waiting process (Ctrl-C) kills it as well.
- ``watch_parent`` (run in the child): when the process that started it dies (a killed worker or pool process),
  the child removes the case's temporary folders and kills its own process group: nothing outlives its case.
- A completed case with an output folder of its own (local pool) gets its ``case.json`` from here, so a case
  that finished while the client was being interrupted is reused by the next run.
"""
from __future__ import annotations

import hashlib
import io
import json
import os
import pickle
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import zipfile
from pathlib import Path

from .code_hash import CODE_PACKAGES, own_package_folders, source_hash

POLL_S = 0.2
WATCH_S = 0.25


def _sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def cached_fmu(sha: str, file_name: str, data: bytes) -> Path:
    """Write shipped FMU bytes once per machine (content-addressed) and return the local path."""
    folder = Path(tempfile.gettempdir()) / "dcw-cosim-fmus" / sha
    path = folder / file_name
    if path.is_file() and _file_sha256(path) == sha:
        return path
    if _sha256_bytes(data) != sha:
        raise RuntimeError(f"the FMU {file_name} shipped to {socket.gethostname()} is corrupt (SHA-256 mismatch)")
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / f".{file_name}.{os.getpid()}.{threading.get_ident()}.part"
    tmp.write_bytes(data)
    os.replace(tmp, path)
    return path


# compiled libraries the client ships with its code (built at install; the FMUs carry their own): the MCAP
# record builder, loaded by the master on the worker (a worker of another platform cannot load it: a clear error)
SHIPPED_LIBRARIES = ("orchestrator/log/_dcw_logrec.so", "orchestrator/log/_dcw_logrec.dylib",
                     "orchestrator/log/_dcw_logrec.dll")


def _shipped(name: str, root: Path, p: Path) -> bool:
    if not p.is_file() or "__pycache__" in p.parts:
        return False
    return (p.suffix not in (".pyc", ".so", ".dylib", ".dll", ".fmu")
            or f"{name}/{p.relative_to(root).as_posix()}" in SHIPPED_LIBRARIES)


def code_zip(names=CODE_PACKAGES) -> bytes:
    """The client's packages (every file but caches and compiled files, except SHIPPED_LIBRARIES) as a zip,
    in a fixed order with fixed dates."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, root in sorted(own_package_folders(names).items()):
            for p in sorted(root.rglob("*")):
                if _shipped(name, root, p):
                    info = zipfile.ZipInfo(f"{name}/{p.relative_to(root).as_posix()}", (1980, 1, 1, 0, 0, 0))
                    zf.writestr(info, p.read_bytes(), zipfile.ZIP_DEFLATED)
    return buf.getvalue()


def shipped_code(data: bytes) -> Path:
    """The folder the code zip is unpacked into, once per machine: ``$TMPDIR/dcw-cosim-code/<sha256>``."""
    sha = _sha256_bytes(data)
    parent = Path(tempfile.gettempdir()) / "dcw-cosim-code"
    folder = parent / sha[:32]
    if (folder / ".complete").is_file():
        return folder
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{sha[:12]}-", dir=parent))
    zipfile.ZipFile(io.BytesIO(data)).extractall(tmp)
    (tmp / ".complete").write_text(sha + "\n")
    try:
        os.rename(tmp, folder)
    except OSError:                      # another task unpacked it first
        shutil.rmtree(tmp, ignore_errors=True)
    return folder


def worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def case_meta(payload: dict, result: dict) -> dict:
    """case.json of a completed case: its inputs' fingerprint, values, FMUs, log and provenance."""
    summary = result.get("summary") or {}
    return {"case": payload["case"], "fingerprint": payload["fingerprint"], "values": payload["values"],
            "fmus": {c: f["sha256"] for c, f in payload["fmus"].items()},
            "log": Path(summary["log"]).name if summary.get("log") else None,
            "worker": result.get("worker"), "code": result.get("code"), "backend": result.get("backend")}


def _kill_group(proc) -> None:
    if proc is not None and proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()


def _progress(path: Path) -> float | None:
    try:
        return float(path.read_text())
    except (OSError, ValueError):
        return None


def _child_env(code_dir: Path | None) -> dict:
    env = dict(os.environ)
    paths = ([str(code_dir)] if code_dir else []) + [p for p in sys.path if p]
    env["PYTHONPATH"] = os.pathsep.join(paths + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return env


def run_child(payload: dict, fmu_paths: dict, out: Path, cleanup: list, code_dir: Path | None = None,
              poll=None) -> dict:
    """``python -m orchestrator.sweep.case JOB RESULT`` in a new process group, watched (module docstring)."""
    work = Path(tempfile.mkdtemp(prefix="dcw-case-"))
    proc = None
    try:
        job, res = work / "job.pickle", work / "result.pickle"
        prog = Path(payload.get("progress_file") or work / "progress")
        job.write_bytes(pickle.dumps({"payload": payload, "fmus": {k: str(v) for k, v in fmu_paths.items()},
                                      "out": str(out), "cleanup": [str(work), *map(str, cleanup)],
                                      "parent": os.getpid(), "progress": str(prog)}))
        proc = subprocess.Popen([sys.executable, "-m", "orchestrator.sweep.case", str(job), str(res)],
                                env=_child_env(code_dir), cwd=work, stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, start_new_session=True)
        while True:
            try:
                rc = proc.wait(timeout=POLL_S)
                break
            except subprocess.TimeoutExpired:
                if poll is not None and poll(_progress(prog)):
                    _kill_group(proc)
                    return {"status": "not run", "error": "cancelled (Ctrl-C on the client)"}
        if res.is_file():
            return pickle.loads(res.read_bytes())
        return {"status": "error", "error": f"the case's process died (exit code {rc}) without a result — a "
                                            "crash in an FMU's native code?"}
    finally:
        _kill_group(proc)
        shutil.rmtree(work, ignore_errors=True)


def _collect_files(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def run_case_process(payload: dict, blobs: dict | None = None, code: bytes | None = None, poll=None) -> dict:
    """Run one case in a child process (module docstring); never raises for a failing case."""
    result = {"case": payload["case"], "fingerprint": payload["fingerprint"], "status": "error", "error": None,
              "summary": None, "files": None, "worker": worker_name()}
    temp = None
    try:
        if payload.get("out_dir"):
            out = Path(payload["out_dir"])
        else:
            temp = Path(tempfile.mkdtemp(prefix="dcw-sweep-"))
            out = temp / "run"
        fmu_paths = {}
        for comp, f in payload["fmus"].items():
            fmu_paths[comp] = (cached_fmu(f["sha256"], f["file_name"], blobs[f["sha256"]])
                               if blobs is not None and f["sha256"] in blobs else Path(f["path"]))
        code_dir = shipped_code(code) if code is not None else None
        result.update(run_child(payload, fmu_paths, out, [temp] if temp else [], code_dir, poll))
        result["worker"] = worker_name()
        if temp is not None and out.is_dir():
            result["files"] = _collect_files(out)
        if payload.get("out_dir") and result["status"] == "completed":
            (out / "case.json").write_text(json.dumps(case_meta(payload, result), indent=2) + "\n")
    except (OSError, RuntimeError) as exc:
        result.update(status="error", error=f"on worker {worker_name()}: {exc}")
    finally:
        if temp is not None:
            shutil.rmtree(temp, ignore_errors=True)
    return result


def watch_parent(parent_pid: int, cleanup: list) -> None:
    """In the child: when ``parent_pid`` is no longer the parent, remove ``cleanup`` and kill this group."""

    def loop():
        while os.getppid() == parent_pid:
            time.sleep(WATCH_S)
        for d in cleanup:
            shutil.rmtree(d, ignore_errors=True)
        os.killpg(os.getpgrp(), signal.SIGKILL)

    threading.Thread(target=loop, name="dcw-parent-watch", daemon=True).start()


def client_code_hash() -> str:
    """The source hash of the packages this process imports (code_hash.source_hash)."""
    return source_hash(own_package_folders())


def remote_case(payload: dict, blobs: dict, code: bytes, cancel_event: str, topic: str) -> dict:
    """The Dask task of one case (sent by value, dask_backend.py): the case in a child process running the
    shipped ``code``; its progress goes to the client as ``topic`` events, and it is killed once the client
    sets the Dask Event ``cancel_event`` (Ctrl-C)."""
    from distributed import Event, get_worker

    worker = get_worker()
    cancel = Event(cancel_event)
    state = {"last": 0.0, "frac": None}

    def poll(frac):
        now = time.monotonic()
        if now - state["last"] < 1.0:
            return False
        state["last"] = now
        if frac is not None and frac != state["frac"]:
            state["frac"] = frac
            worker.log_event(topic, {"case": payload["case"], "progress": frac})
        return cancel.is_set()

    result = run_case_process(payload, blobs, code, poll)
    result["worker"] = f"{worker.address} ({result.get('worker')})"
    return result
