"""FE dataset over the whole design space for calibrating the reduced-order finger: a scrambled Sobol set of
designs spanning every parameter's range (b 6-14 mm, sidewall 1-4 mm so W = b + 2 d spans 8-22 mm, a 2-4 mm,
H 6-10 mm, n 6-15, x 9-13 mm, about the initial design), each run by the FE from 0 to 0.5 MPa, to its first
self-contact or past the maximum of its pressure (the ballooning limit point: a pressure-controlled finger cannot
go beyond it; the path past it is followed for VOLUME_STEPS volume-controlled steps, enough to find the maximum).
`python -m softgrip.design.fea_dataset --count 16 --out FILE` (re)generates it; results are cached per design, so
an interrupted generation resumes."""
from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.stats import qmc

from ..plant.geometry import MM, initial_design
from .fea import COARSE_H, run_designs

RANGES = {"b": (6.0, 14.0), "d": (1.0, 4.0), "a": (2.0, 4.0), "H": (6.0, 10.0), "n": (6, 15), "x": (9.0, 13.0)}
PRESSURE = 0.5e6
VOLUME_STEPS = 8
SEED = 2026
DATASET = Path(__file__).resolve().parent / "data" / "fea_dataset.json"


def sobol_designs(count: int, seed: int = SEED) -> list:
    """The first `count` designs of the scrambled Sobol sequence (seed fixed), about the initial design (m)."""
    u = qmc.Sobol(d=len(RANGES), scramble=True, seed=seed).random(count)
    out = []
    for row in u:
        v = {k: lo + r * (hi - lo) for (k, (lo, hi)), r in zip(RANGES.items(), row)}
        b, d = v["b"] * MM, v["d"] * MM
        out.append(replace(initial_design(), airbag_length=b, width=b + 2 * d, airbag_width=v["a"] * MM,
                           airbag_depth=v["H"] * MM, n_airbags=int(round(v["n"])), pitch=v["x"] * MM))
    return out


def generate(count: int, out: Path = DATASET, h: float = COARSE_H, workers=None, scheduler=None) -> dict:
    """Runs the FE on `count` Sobol designs at 0.5 MPa gauge with element size h (m), stopping at contact, and writes
    the dataset JSON to out; returns it.
    """
    designs = sobol_designs(count)
    t0 = time.perf_counter()
    failures = []
    results = run_designs(designs, PRESSURE, h=h,
                          options={"blocked": False, "stop_at_contact": True, "max_volume_steps": VOLUME_STEPS},
                          workers=workers, scheduler=scheduler, skip_failed=True, failures=failures,
                          progress=lambda d, n, r: print(f"  {d}/{n} designs, {time.perf_counter() - t0:.0f} s",
                                                         file=sys.stderr, flush=True))
    data = {"generator": "softgrip.design.fea_dataset", "seed": SEED, "count": count, "element_size": h,
            "pressure": PRESSURE,
            "designs": [{"geometry": d.as_dict(), "result": r.as_dict()} for d, r in zip(designs, results) if r],
            "failed": [{"geometry": designs[i].as_dict(), "error": msg} for i, msg in sorted(failures)]}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(data, indent=1))
    return data


def main(argv=None) -> int:
    """The `python -m softgrip.design.fea_dataset` command (--mesh in mm); returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m softgrip.design.fea_dataset", description=__doc__)
    ap.add_argument("--count", type=int, default=16)
    ap.add_argument("--out", type=Path, default=DATASET)
    ap.add_argument("--mesh", type=float, default=COARSE_H / MM, help="element size in mm")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--scheduler", default=None)
    a = ap.parse_args(argv)
    generate(a.count, a.out, a.mesh * MM, a.workers, a.scheduler)
    return 0


if __name__ == "__main__":
    sys.exit(main())
