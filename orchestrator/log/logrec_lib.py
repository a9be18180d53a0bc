"""The compiled record builder of the MCAP log (logrec.c): one plain shared library, built when the package
is installed (setup.py: an Extension linked as a plain shared library, no Python C API, loaded with ctypes,
so its calls release the GIL); a missing C compiler stops the install.

``load()`` finds the library (env ``DCW_COSIM_LOGREC_PATH``, else next to this module), checks that it was
built from the present sources (a stale library after an edit of a .c or .h file is a clear error naming the
rebuild command) and keeps it for the process. The Python reference path (orchestrator/log/signal_batch.py)
runs only when asked for: env ``DCW_COSIM_LOG_RECORDS=python``.

This module imports nothing but the standard library: setup.py loads it by path to compute the hash.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import platform
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCES = ("logrec.c", "logrec_pow10.h", "logrec_id.c")      # compiled: the .c files; hashed: all but the last
LIB_STEM = "_dcw_logrec"
REBUILD = "pip install -e . (or `python setup.py build_ext --inplace` in the source tree)"


class LogRecordsLibraryError(RuntimeError):
    """The compiled record builder is missing, stale or cannot be loaded."""


def library_filename() -> str:
    """``_dcw_logrec`` with the platform's shared-library suffix."""
    return LIB_STEM + {"Windows": ".dll", "Darwin": ".dylib"}.get(platform.system(), ".so")


def sources_hash(root: Path = HERE) -> str:
    """sha256 (16 hex digits) over the sources (name and bytes; logrec_id.c, which receives it, excluded)."""
    h = hashlib.sha256()
    for rel in SOURCES[:-1]:
        h.update(rel.encode() + b"\0" + (Path(root) / rel).read_bytes() + b"\0")
    return h.hexdigest()[:16]


def python_requested() -> bool:
    """True when env ``DCW_COSIM_LOG_RECORDS`` asks for the Python reference path."""
    return os.environ.get("DCW_COSIM_LOG_RECORDS", "").strip().lower() == "python"


_LIB = None


def load():
    """The ctypes library (loaded once per process); LogRecordsLibraryError when missing, stale or unloadable."""
    global _LIB
    if _LIB is not None:
        return _LIB
    env = os.environ.get("DCW_COSIM_LOGREC_PATH")
    path = Path(env).expanduser() if env else HERE / library_filename()
    if not path.is_file():
        raise LogRecordsLibraryError(
            f"the compiled MCAP record builder of dcw-cosim ({path}) is not built. Build it with {REBUILD}, "
            "which needs a C compiler; or ask for the Python reference path (env DCW_COSIM_LOG_RECORDS=python).")
    try:
        lib = ctypes.CDLL(str(path))
        lib.dcw_logrec_hash.restype = ctypes.c_char_p
        built = lib.dcw_logrec_hash().decode()
    except (OSError, AttributeError) as exc:
        raise LogRecordsLibraryError(f"the compiled MCAP record builder {path} cannot be loaded ({exc}); "
                                     f"rebuild it with {REBUILD}") from None
    try:
        expected = sources_hash()
    except OSError:
        expected = None
    if expected is not None and built != expected:
        raise LogRecordsLibraryError(
            f"the compiled MCAP record builder {path} was built from other C sources (hash {built}) than this "
            f"package's (hash {expected}); rebuild it with {REBUILD}")
    _declare(lib)
    _LIB = lib
    return lib


def _declare(lib) -> None:
    p, i64 = ctypes.c_void_p, ctypes.c_int64
    lib.dcw_log_numbers.argtypes = [i64, p, p, p]
    lib.dcw_log_numbers.restype = i64
    lib.dcw_log_records.argtypes = [i64, p, p, p, p, p, p, p, p, p, i64, p, i64, p, p, p]
    lib.dcw_log_records.restype = i64
    lib.dcw_rows_build.argtypes = [i64, i64, p, p, ctypes.c_int32, p, p, p, p, p, p, p, i64, p, i64, p, p, p]
    lib.dcw_rows_build.restype = i64
    lib.dcw_log_message_indexes.argtypes = [i64, p, p, p, i64, p, p, p]
    lib.dcw_log_message_indexes.restype = i64
