"""Builds the compiled kernels (vehicle_component/cbuild.py) and the MCAP log's record builder
(orchestrator/log/logrec_lib.py), each as one plain shared library loaded by ctypes.

The rest of the packaging is in pyproject.toml. A setuptools Extension is used only for its compiler driver:
a library has no Python module init (no Python C API, loaded with ctypes), so its file name carries no
ABI tag and its exported symbols are the C functions. A missing or failing C compiler stops the install.
"""
import importlib.util
import os
import platform
import shutil
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("_dcw_cbuild", HERE / "vehicle_component" / "cbuild.py")
cbuild = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cbuild)
_spec = importlib.util.spec_from_file_location("_dcw_logrec_lib", HERE / "orchestrator" / "log" / "logrec_lib.py")
logrec = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(logrec)


class BuildCtypesLibrary(build_ext):
    """build_ext for plain shared libraries: no PyInit_ export, the platform's library suffix."""

    def get_export_symbols(self, ext):
        return ext.export_symbols

    def get_ext_filename(self, fullname):
        parts = fullname.split(".")
        suffix = {"Windows": ".dll", "Darwin": ".dylib"}.get(platform.system(), ".so")
        return str(Path(*parts[:-1], parts[-1] + suffix))

    def copy_file(self, infile, outfile, *args, **kwargs):
        """Replace the library atomically: a process that has it loaded keeps its (unlinked) copy."""
        outfile = str(outfile)
        if os.path.isdir(outfile):
            outfile = os.path.join(outfile, os.path.basename(infile))
        tmp = outfile + ".tmp"
        shutil.copy2(infile, tmp)
        os.replace(tmp, outfile)
        return outfile, 1

    def run(self):
        try:
            super().run()
        except Exception as exc:      # distutils' CompileError / LinkError / missing compiler
            raise SystemExit(f"dcw-cosim: the compiled kernels or log record builder could not be built ({exc}); "
                             "a C compiler (cc/gcc) is needed to install dcw-cosim") from None


kernels = Extension(
    f"vehicle_component.{cbuild.LIB_STEM}",
    sources=[f"vehicle_component/{s}" for s in cbuild.SOURCES],
    define_macros=[("DCW_KERNELS_HASH", f'"{cbuild.sources_hash(HERE / "vehicle_component")}"')],
    extra_compile_args=["-O3"] if platform.system() != "Windows" else [],
    libraries=["m"] if platform.system() != "Windows" else [],
    export_symbols=[],
)

log_records = Extension(
    f"orchestrator.log.{logrec.LIB_STEM}",
    sources=[f"orchestrator/log/{s}" for s in logrec.SOURCES if s.endswith(".c")],
    define_macros=[("DCW_LOGREC_HASH", f'"{logrec.sources_hash(HERE / "orchestrator" / "log")}"')],
    extra_compile_args=["-O2"] if platform.system() != "Windows" else [],
    libraries=["m"] if platform.system() != "Windows" else [],
    export_symbols=[],
)

setup(ext_modules=[kernels, log_records], cmdclass={"build_ext": BuildCtypesLibrary})
