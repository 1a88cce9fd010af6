"""Compiling the package's small C kernels (plant, truth plant) on first use, cached by source content."""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path


# Where compiled kernels are kept ($SOFTGRIP_CACHE or ~/.cache/softgrip).
def cache_dir() -> Path:
    return Path(os.environ.get("SOFTGRIP_CACHE") or Path.home() / ".cache" / "softgrip")


# Builds `source` (plus the headers it includes from include_dirs; every .h there is part of the cache key) into a shared library named after `name`
# and the content of every file; returns its path, or None when there is no C compiler.
def build_shared(name: str, source: Path, headers: tuple[Path, ...] = (), include_dirs: tuple[Path, ...] = ()):
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        return None
    digest = hashlib.sha256()
    every_header = sorted({*headers, *(h for d in include_dirs for h in Path(d).glob("*.h"))})
    for path in (source, *every_header):
        digest.update(path.read_bytes())
    out = cache_dir() / f"{name}_{digest.hexdigest()[:16]}.so"
    if out.exists():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent) as tmp:
        tmp_out = Path(tmp) / out.name
        cmd = [cc, "-O2", "-shared", "-fPIC", "-std=c99", *(f"-I{d}" for d in include_dirs),
               "-o", str(tmp_out), str(source), "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f"compiling {source.name} failed: {res.stderr.strip()}")
        os.replace(tmp_out, out)
    return out
