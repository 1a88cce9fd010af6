"""Compiles truth_kernel.c with the system C compiler (cached by source hash) and loads it with ctypes."""
from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from ...errors import SoftgripError

SOURCE = Path(__file__).with_name("truth_kernel.c")
_DP = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
_LIB = None


# The compiled truth kernel (ctypes.CDLL); raises SoftgripError without a C compiler.
def load():
    global _LIB
    if _LIB is not None:
        return _LIB
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise SoftgripError("the synthetic-log generator needs a C compiler (cc or gcc)")
    src = SOURCE.read_bytes()
    cache = Path(os.environ.get("SOFTGRIP_CACHE") or Path.home() / ".cache" / "softgrip")
    out = cache / f"softgrip_truth_{hashlib.sha256(src).hexdigest()[:16]}.so"
    if not out.exists():
        cache.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=cache) as tmp:
            tmp_out = Path(tmp) / out.name
            res = subprocess.run([cc, "-O2", "-shared", "-fPIC", "-std=c99", "-o", str(tmp_out), str(SOURCE), "-lm"],
                                 capture_output=True, text=True)
            if res.returncode != 0:
                raise SoftgripError(f"compiling the truth kernel failed: {res.stderr.strip()}")
            os.replace(tmp_out, out)
    lib = ctypes.CDLL(str(out))
    lib.truth_run.restype = ctypes.c_int
    lib.truth_run.argtypes = [ctypes.c_int, ctypes.c_int] + [_DP] * 13
    _LIB = lib
    return lib
