"""The compiled kernel (kernel.c) of WheelRailContact.evaluate, loaded with ctypes.

kernel.c is part of the compiled kernels built at install (vehicle_component/cbuild.py); with env
`DCW_COSIM_NO_CKERNEL=1` (or `use_kernel=False`) the numpy implementation runs instead — same equations,
same results to rounding (tests/test_contact_kernel.py). `load_kernel(path=...)` loads another build.
"""
from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from .. import cbuild

__all__ = ["FIELDS", "PARAM_NAMES", "field_layout", "load_kernel", "kernel_source_path"]

FIELDS = (("force_N", (3,)), ("moment_Nm", (3,)), ("Q_N", (2,)), ("Y_N", (2,)), ("state", (2,)),
          ("derailed", (2,)), ("contact_angle_rad", (2,)), ("creepage", (2, 3)), ("normal_N", (2, 2)),
          ("penetration_m", (2, 2)), ("side_force_N", (2, 3)), ("ground_force_N", (2, 3)), ("depth_m", (2,)),
          ("lv_ratio", (2,)), ("nadal_limit", (2,)), ("flange_climb", (2,)), ("semi_axes_m", (2, 2, 2)),
          ("wheel_force_N", (2, 3)), ("out_of_domain", (2,)), ("overlap_m", (2,)),
          ("part_force_N", (3,)), ("part_overlap_m", (1,)))
PARAM_NAMES = ("u0", "du", "q0", "dq", "phis", "z_ref", "Yt", "cy0", "cy1", "cr0", "cr1", "fy0", "fy1", "rlo0", "rlo1",
               "rhi0", "rhi1", "u_climb", "u_fall", "mu", "alpha_hc", "v_floor", "K_side", "alpha_side", "hw",
               "h_g", "k_g", "c_g", "ramp", "mu_g", "v_reg", "D1", "D2", "sh_y", "sh_r", "sh_c", "phi_max", "ood_h", "pen_max",
               "pk", "pc", "pramp", "pmu", "pa0", "pa1", "pa2", "pr0", "pr1", "pr2") + tuple(
    f"s{q}{k}" for q in "ar" for k in range(7))          # rail-side circles: axial offsets, radii (model.py S1)


def field_layout(n: int):
    """[(name, start, stop, shape)] of the flat field-major output buffer for n wheelsets."""
    out, off = [], 0
    for name, shp in FIELDS:
        size = int(np.prod(shp)) * n
        out.append((name, off, off + size, (n,) + shp))
        off += size
    return out, off


def kernel_source_path() -> Path:
    return Path(__file__).with_name("kernel.c")


_LOADED: dict = {}


def load_kernel(cache_dir=None, path=None):
    """ctypes function `dcw_contact_eval` (with `.with_rails`, see _declare) of the compiled kernels
    (cbuild.load), or of the library file `path`; None when env DCW_COSIM_NO_CKERNEL asks for the numpy path.
    cache_dir: unused (the library is built at install). cbuild.CompiledKernelsError when the library is not built."""
    if cbuild.numpy_requested("DCW_COSIM_NO_CKERNEL"):
        return None
    if path is None:
        return _declare(cbuild.load())
    try:
        key = str(Path(path).resolve())
        if key in _LOADED:
            return _LOADED[key]
        _LOADED[key] = _declare(ctypes.CDLL(str(path)))
        return _LOADED[key]
    except (OSError, AttributeError) as exc:
        raise cbuild.CompiledKernelsError(f"contact kernel library {path} cannot be loaded ({exc})") from None


def _declare(lib):
    """`dcw_contact_eval` (both rails present), with `dcw_contact_eval_rails` (a per-wheelset rail_present
    array as a last argument) as its attribute `with_rails`."""
    args = [ctypes.c_int, ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p,
            ctypes.c_int, ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p]
    f = lib.dcw_contact_eval
    f.argtypes, f.restype = args, ctypes.c_int
    g = lib.dcw_contact_eval_rails
    g.argtypes, g.restype = args + [ctypes.c_void_p], ctypes.c_int
    f.with_rails = g
    return f
