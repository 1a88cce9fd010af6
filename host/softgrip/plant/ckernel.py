"""Builds kernel.c with the system C compiler into a cache directory on first use and loads it with ctypes.

Cache: $SOFTGRIP_CACHE or ~/.cache/softgrip, keyed by a hash of the source. Returns None (the caller falls
back to the Python reference) when no compiler is found; set SOFTGRIP_PLANT_KERNEL=python to force that."""
from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

SOURCE = Path(__file__).with_name("kernel.c")
_LIB = None
_TRIED = False

_DP = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
_U8 = ctypes.c_void_p


def _cache_dir() -> Path:
    return Path(os.environ.get("SOFTGRIP_CACHE") or Path.home() / ".cache" / "softgrip")


# Compiles kernel.c (once per source version) and returns the shared-library path, or None without a compiler.
def build() -> Path | None:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        return None
    src = SOURCE.read_bytes()
    tag = hashlib.sha256(src).hexdigest()[:16]
    out = _cache_dir() / f"softgrip_plant_{tag}.so"
    if out.exists():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent) as tmp:
        tmp_out = Path(tmp) / out.name
        cmd = [cc, "-O2", "-shared", "-fPIC", "-std=c99", "-o", str(tmp_out), str(SOURCE), "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f"compiling the plant kernel failed: {res.stderr.strip()}")
        os.replace(tmp_out, out)
    return out


# The loaded kernel library (ctypes.CDLL) or None when the Python reference must be used.
def load():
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
    _LIB = lib
    return lib
