"""Design-model speed: 1000 quasi-static designs in one vectorised call, against a per-design loop."""
from __future__ import annotations

import time

import numpy as np

from . import Figure
from ..design.sweep import angles_deg, vary
from ..plant.geometry import MM, initial_design


def run() -> list[Figure]:
    """Figures of the design tools: time (s) of 1000 quasi-static designs at 70 kPa, vectorised against one per call,
    and the FE calibration figures.
    """
    base = initial_design()
    widths = np.linspace(14, 22, 1000) * MM
    designs = [vary(base, "W", w) for w in widths]
    start = time.perf_counter()
    angles_deg(designs, 70e3)
    vec = time.perf_counter() - start
    start = time.perf_counter()
    for d in designs[:50]:
        angles_deg([d], 70e3)
    loop = (time.perf_counter() - start) * 1000 / 50
    figs = [Figure("1000 quasi-static designs (vectorised)", round(vec, 4), "s", "<= 1", vec <= 1.0,
                   f"one design per call: {loop:.2f} s per 1000 ({loop / vec:.0f}x slower)")]
    return figs + _fe_calibration()


# The reduced model refitted on the stored FE study: fit error, leave-one-parameter-out CV, speed.
def _fe_calibration() -> list[Figure]:
    from ..design.fea_calibration import calibrate
    c = calibrate()
    folds = ", ".join(f"{k} {v['median_abs_deg']:.0f}/{v['max_abs_deg']:.0f}" for k, v in c["lopo"].items())
    med = max(v["median_abs_deg"] for v in c["lopo"].values())
    return [Figure("reduced vs FE, fitted on the FE study (median)", round(c["fit_median_abs_deg"], 2), "deg", "<= 5",
                   c["fit_median_abs_deg"] <= 5, note=f"max {c['fit_max_abs_deg']:.1f} deg over {c['points']} FE points"),
            Figure("reduced vs FE, leave-one-parameter-out (worst fold median)", round(med, 2), "deg", "<= 5", med <= 5,
                   note=f"median/max per held-out sweep: {folds}"),
            Figure("reduced vs FE, leave-one-parameter-out (worst)", round(c["lopo_worst_deg"], 1), "deg", "<= 15",
                   c["lopo_worst_deg"] <= 15),
            Figure("reduced vs FE on dataset designs left out of the fit (median)", round(c["unseen_median_abs_deg"], 1),
                   "deg", "<= 5", c["unseen_median_abs_deg"] <= 5,
                   note=f"max {c['unseen_max_abs_deg']:.1f} deg (target <= 15) over {c['unseen_points']} FE points of "
                        f"{c['unseen_designs']} Sobol designs, each predicted by a fit without it, up to contact or the "
                        "pressure maximum"),
            Figure("FE-calibrated reduced model speed", round(c["designs_per_s"]), "designs/s", ">= 1000",
                   c["designs_per_s"] >= 1000)]
