"""Mould generator: `softgrip design mould --out build/mould` on the final design (whole command, in a fresh
process), where its time goes, the casting volumes against finger_solid, and manifold3d's install size."""
from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

from . import Figure
from ..design.mould import build_mould
from ..design.mould.write import mould_files, write_files
from ..plant.geometry import final_design


def _install_size_mb(dist: str) -> float:
    files = metadata.distribution(dist).files or []
    return sum(Path(f.locate()).stat().st_size for f in files if Path(f.locate()).is_file()) / 1e6


def run() -> list[Figure]:
    """Figures of the mould generator: wall time (s) of `design mould` in a fresh process, its volume checks (%: the
    casting cavity against the finger's silicone, the cores against n a b H + passage), manifold3d's install size (MB).
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "softgrip", "design", "mould", "--out", "build/mould"],
                       capture_output=True, text=True)
    command = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if r.returncode != 0:
        raise RuntimeError(f"design mould failed: {r.stderr.strip()}")
    g = final_design()
    t0 = time.perf_counter()
    mould = build_mould(g)
    cast = mould.casting_volume()  # evaluates every boolean
    t1 = time.perf_counter()
    files = mould_files(mould, preview=False)
    t2 = time.perf_counter()
    files = mould_files(mould, preview=True)
    t3 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        write_files(files, Path(tmp))
    t4 = time.perf_counter()
    silicone = mould.finger.silicone_volume
    cores = mould.cores().volume() + (mould.socket_solid ^ mould.passage_solid()).volume()
    expected = g.n_airbags * g.airbag_volume + sum(b.volume for b in mould.finger.passage)
    split = (f"CPU {cpu:.2f} s of it; booleans {t1 - t0:.2f} s, STL+3MF {t2 - t1:.2f} s, pictures {t3 - t2 - (t2 - t1):.2f} s, "
             f"write {t4 - t3:.3f} s (in-process)")
    return [
        Figure("design mould --out build/mould (final design, fresh process)", round(command, 2), "s", "<= 10",
               command <= 10.0, split, "shared machine: noisy"),
        Figure("casting cavity vs finger_solid silicone", round((cast / silicone - 1) * 100, 3), "%", "|x| <= 1",
               abs(cast / silicone - 1) <= 0.01, f"cavity {cast * 1e6:.3f} cm^3, silicone {silicone * 1e6:.3f} cm^3",
               "the tube fills the difference (its socket)"),
        Figure("cores vs n a b H + passage", round((cores / expected - 1) * 100, 3), "%", "|x| <= 1",
               abs(cores / expected - 1) <= 0.01, f"cores {cores * 1e9:.1f} mm^3, n a b H + passage "
               f"{expected * 1e9:.1f} mm^3", "1 deg draft; exact without draft"),
        Figure("manifold3d install size", round(_install_size_mb("manifold3d"), 1), "MB", "",
               None, "build123d + OCP measured once at ~1 GB of site-packages (docs/design.md)"),
    ]
