"""Builds kernel.c with the system C compiler into a cache directory on first use and loads it with ctypes.

Cache: $SOFTGRIP_CACHE or ~/.cache/softgrip, keyed by a hash of the source and pneumatics.h. Returns None (the caller falls
back to the Python reference) when no compiler is found; set SOFTGRIP_PLANT_KERNEL=python to force that."""
from __future__ import annotations

import ctypes
import os
from pathlib import Path

import numpy as np

from ..cbuild import build_shared

SOURCE = Path(__file__).with_name("kernel.c")
HEADER = Path(__file__).with_name("pneumatics.h")
_LIB = None
_TRIED = False

_DP = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
_U8 = ctypes.c_void_p


def build() -> Path | None:
    """Compiles kernel.c (once per source version) and returns the shared-library path, or None without a compiler."""
    return build_shared("softgrip_plant", SOURCE, (HEADER,), (SOURCE.parent,))


def load():
    """The loaded kernel library (ctypes.CDLL) or None when the Python reference must be used."""
    global _LIB, _TRIED
    if _TRIED:
        return _LIB
    _TRIED = True
    if os.environ.get("SOFTGRIP_PLANT_KERNEL", "").lower() == "python":
        return None
    path = build()
    if path is None:
        return None
    lib = ctypes.CDLL(str(path))
    lib.sg_step.restype = None
    lib.sg_step.argtypes = [ctypes.c_int, ctypes.c_double, _U8, _U8, ctypes.c_double, _DP, _DP, _DP, _DP, _DP]
    lib.sg_replay.restype = None
    lib.sg_replay.argtypes = [ctypes.c_int, ctypes.c_int, _DP, _U8, _U8, _DP, _DP, _DP, _DP, _DP, _DP,
                              _DP, _DP, _DP, _DP]
    # the same entry with plain integer addresses: no per-call array conversion (Plant.hold_bits)
    lib.sg_step_bits.restype = None
    lib.sg_step_bits.argtypes = [ctypes.c_int, ctypes.c_double, ctypes.c_uint, ctypes.c_int, ctypes.c_double,
                                 _U8, _U8, _U8, _U8, _U8]
    lib.sg_sense.restype = None
    lib.sg_sense.argtypes = [ctypes.c_int, _U8, _U8, _U8, _U8, ctypes.c_double, ctypes.c_double, ctypes.c_double,
                             _U8, ctypes.c_int, _U8]
    _LIB = lib
    return lib
