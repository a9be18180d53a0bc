"""The code part of a sweep case's cache key: the package version and a SHA-256 over the sources of the
orchestrator, the two component libraries and the FMU sources (.py, .c, .h, .yaml), so that any change to the
code re-runs every case (orchestrator/sweep/runner.py)."""
from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
from importlib import metadata
from pathlib import Path

CODE_PACKAGES = ("orchestrator", "vehicle_component", "wall_component", "fmus_src")
CODE_SUFFIXES = (".py", ".c", ".h", ".yaml")


def package_version() -> str:
    try:
        return metadata.version("dcw-cosim")
    except metadata.PackageNotFoundError:       # run from a checkout without installing it
        return "not installed"


def package_folders(names=CODE_PACKAGES) -> dict[str, Path]:
    """Where each package's sources are (a package that cannot be found is left out)."""
    folders = {}
    for name in names:
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.submodule_search_locations:
            folders[name] = Path(list(spec.submodule_search_locations)[0])
    return folders


def own_package_folders(names=CODE_PACKAGES) -> dict[str, Path]:
    """The packages installed beside this ``orchestrator`` (in the folder that holds it; else the first on
    ``sys.path``): the code this process ships and hashes. Never a copy that another import left in
    ``sys.modules``: a pythonfmu FMU loaded in this process imports ``wall_component`` from its own extracted
    resources folder, which ``find_spec`` would then return."""
    root = Path(__file__).resolve().parents[2]
    folders = {}
    for name in names:
        here = root / name
        if (here / "__init__.py").is_file():
            folders[name] = here
            continue
        spec = importlib.machinery.PathFinder.find_spec(name)
        if spec is not None and spec.submodule_search_locations:
            folders[name] = Path(list(spec.submodule_search_locations)[0])
    return folders


def source_hash(folders: dict[str, Path]) -> str:
    """SHA-256 over every source file's path (relative to its package) and bytes, in sorted order."""
    h = hashlib.sha256()
    for name in sorted(folders):
        root = folders[name]
        files = sorted(p for p in root.rglob("*") if p.suffix in CODE_SUFFIXES and p.is_file()
                       and "__pycache__" not in p.parts)
        for p in files:
            rel = f"{name}/{p.relative_to(root).as_posix()}".encode()
            data = p.read_bytes()
            h.update(len(rel).to_bytes(4, "little") + rel + len(data).to_bytes(8, "little") + data)
    return h.hexdigest()


def code_fingerprint() -> dict[str, str]:
    """What of the code a case's results depend on: {"version": ..., "sources": sha256}."""
    return {"version": package_version(), "sources": source_hash(own_package_folders())}
