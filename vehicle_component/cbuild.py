"""The compiled kernels of the vehicle: one plain shared library, built when the package is installed.

Sources (C99, libm only): vkernel.c (right-hand side, kinematics, track), vstep.c (whole RK4 steps in one
call, and the outputs on flat ground in one call), contact/kernel.c (wheel–rail contact), contact/body_track.c (bogie-frame parts against the rails and
the ground), track_structure/tkernel.c (sleepers, ballast, rails) and
kernels_id.c (the hash of these sources, compiled in). ``pip install .`` / ``pip install -e .`` build the
library with setuptools (setup.py: an Extension linked as a plain shared library and loaded with ctypes, no
Python C API), and ``cosim build`` ships it in Vehicle.fmu's ``resources/binaries/<platform>/``; a missing C
compiler is an error at that moment, never a silent fallback at run time.

At run time ``load()`` finds the library (env ``DCW_COSIM_KERNELS_PATH``, next to this package, or an FMU's
resources), checks that it was built from the present sources (a stale library after an edit of a .c file is
a clear error naming the rebuild command) and keeps it for the process. The numpy reference path runs only
when asked for: ``backend="numpy"`` (``model.backend`` of Vehicle.fmu) or, for tests, env
``DCW_COSIM_NO_VKERNEL=1`` (vehicle) / ``DCW_COSIM_NO_CKERNEL=1`` (contact, track structure).

This module imports nothing but the standard library: setup.py loads it by path to compute the hash.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCES = ("vkernel.c", "vstep.c", "contact/kernel.c", "contact/body_track.c", "track_structure/tkernel.c",
           "kernels_id.c")
LIB_STEM = "_dcw_kernels"
REBUILD = ("pip install -e . (or `python setup.py build_ext --inplace` in the source tree)")


class CompiledKernelsError(RuntimeError):
    """The compiled kernels are missing, stale or cannot be loaded (and numpy was not asked for)."""


def default_cache_dir() -> Path:
    """Folder of the contact tables and the steady-state cache: env DCW_COSIM_CACHE, else ~/.cache/dcw-cosim."""
    env = os.environ.get("DCW_COSIM_CACHE")
    return Path(env).expanduser() if env else Path("~/.cache/dcw-cosim").expanduser()


def library_filename() -> str:
    """``_dcw_kernels`` with the platform's shared-library suffix."""
    return LIB_STEM + {"Windows": ".dll", "Darwin": ".dylib"}.get(platform.system(), ".so")


def fmi_platform() -> str:
    """The FMI 2.0 binaries folder name of this platform (linux64, win64, darwin64, ...)."""
    osname = {"Windows": "win", "Darwin": "darwin"}.get(platform.system(), "linux")
    return osname + ("64" if sys.maxsize > 2 ** 32 else "32")


def sources_hash(root: Path = HERE) -> str:
    """sha256 (16 hex digits) over the kernel sources (relative name and bytes, kernels_id.c excluded: it
    receives the hash)."""
    h = hashlib.sha256()
    for rel in SOURCES[:-1]:
        h.update(rel.encode() + b"\0" + (Path(root) / rel).read_bytes() + b"\0")
    return h.hexdigest()[:16]


def _source_hash_or_none():
    try:
        return sources_hash()
    except OSError:
        return None


# read at import: inside a pythonfmu FMU the folder this module came from may be gone when a later instance
# loads (the module stays in sys.modules)
_HASH = _source_hash_or_none()
_LIB = None


def candidate_paths() -> list[Path]:
    """Where ``load`` looks, in order: env DCW_COSIM_KERNELS_PATH, this package, an FMU's resources."""
    out = []
    env = os.environ.get("DCW_COSIM_KERNELS_PATH")
    if env:
        out.append(Path(env).expanduser())
    out.append(HERE / library_filename())
    out.append(HERE.parent / "binaries" / fmi_platform() / library_filename())
    return out


def load():
    """The ctypes library of the compiled kernels (loaded once per process); CompiledKernelsError when it is
    missing, stale or unloadable."""
    global _LIB
    if _LIB is not None:
        return _LIB
    path = next((p for p in candidate_paths() if p.is_file()), None)
    if path is None:
        raise CompiledKernelsError(
            f"the compiled kernels of dcw-cosim ({library_filename()}) are not built: none of "
            f"{', '.join(str(p) for p in candidate_paths())} exists. Build them with {REBUILD}, which needs a "
            "C compiler; or ask for the numpy reference path (model.backend = numpy).")
    try:
        lib = ctypes.CDLL(str(path))
        lib.dcw_kernels_hash.restype = ctypes.c_char_p
        built = lib.dcw_kernels_hash().decode()
    except (OSError, AttributeError) as exc:
        raise CompiledKernelsError(f"the compiled kernels {path} cannot be loaded ({exc}); rebuild them with "
                                   f"{REBUILD}") from None
    if _HASH is not None and built != _HASH:
        raise CompiledKernelsError(
            f"the compiled kernels {path} were built from other C sources (hash {built}) than this package's "
            f"(hash {_HASH}); rebuild them with {REBUILD}")
    _LIB = lib
    return lib


def numpy_requested(var: str) -> bool:
    """True when env ``var`` (DCW_COSIM_NO_VKERNEL / DCW_COSIM_NO_CKERNEL) asks for the numpy path."""
    return os.environ.get(var, "") not in ("", "0")
