"""Compiling the package's small C kernels (plant, truth plant) on first use, cached by source content."""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

OPT_FLAGS = ("-O3",)   # no -ffast-math or -march: the same IEEE results on every x86-64 machine, ~7 % faster than -O2


def cache_dir() -> Path:
    """Where compiled kernels are kept ($SOFTGRIP_CACHE or ~/.cache/softgrip)."""
    return Path(os.environ.get("SOFTGRIP_CACHE") or Path.home() / ".cache" / "softgrip")


def build_shared(name: str, source, headers: tuple[Path, ...] = (), include_dirs: tuple[Path, ...] = (),
                 defines: tuple[str, ...] = ()):
    """Builds `source` (a C file, or a list of C++ files; plus the headers they include from include_dirs) into a shared
    library named after `name` and the content of every file (every .h in include_dirs is part of the cache key);
    returns its path, or None when there is no compiler. defines: extra -D flags.
    """
    sources = [Path(source)] if isinstance(source, (str, os.PathLike)) else [Path(s) for s in source]
    cxx = any(s.suffix == ".cpp" for s in sources)
    if cxx:
        cc = os.environ.get("CXX") or shutil.which("c++") or shutil.which("g++")
    else:
        cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        return None
    digest = hashlib.sha256()
    every_header = sorted({*map(Path, headers), *(h for d in include_dirs for h in Path(d).glob("*.h"))})
    for path in (*sources, *every_header):
        digest.update(path.read_bytes())
    digest.update(" ".join((*OPT_FLAGS, *defines)).encode())
    out = cache_dir() / f"{name}_{digest.hexdigest()[:16]}.so"
    if out.exists():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent) as tmp:
        tmp_out = Path(tmp) / out.name
        std = "-std=c++11" if cxx else "-std=c99"
        cmd = [cc, *OPT_FLAGS, "-shared", "-fPIC", std, *(f"-D{d}" for d in defines),
               *(f"-I{d}" for d in include_dirs),
               "-o", str(tmp_out), *(str(s) for s in sources), "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f"compiling {sources[0].name} failed: {res.stderr.strip()[-2000:]}")
        os.replace(tmp_out, out)
    return out
