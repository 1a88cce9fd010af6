"""Compiles truth_kernel.c with the system C compiler (cached by source hash) and loads it with ctypes."""
from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from ...cbuild import build_shared
from ...errors import SoftgripError

SOURCE = Path(__file__).with_name("truth_kernel.c")
_DP = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
_LIB = None


def load():
    """The compiled truth kernel (ctypes.CDLL); raises SoftgripError without a C compiler."""
    global _LIB
    if _LIB is not None:
        return _LIB
    plant_dir = Path(__file__).resolve().parents[2] / "plant"
    try:
        out = build_shared("softgrip_truth", SOURCE, (plant_dir / "pneumatics.h",), (plant_dir,))
    except RuntimeError as exc:
        raise SoftgripError(f"the truth kernel does not build: {exc}") from None
    if out is None:
        raise SoftgripError("the synthetic-log generator needs a C compiler (cc or gcc)")
    lib = ctypes.CDLL(str(out))
    lib.truth_run.restype = ctypes.c_int
    lib.truth_run.argtypes = [ctypes.c_int, ctypes.c_int] + [_DP] * 11
    _LIB = lib
    return lib
