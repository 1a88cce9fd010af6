"""The reduced-order finger calibrated against the FE: its four factors fitted to FE bending angles (the
FE study's six sweeps along their whole load paths, and the Sobol dataset where it exists), with a
leave-one-parameter-out cross-validation (fit without one sweep, predict it) and the error on FE designs
left out of the fit. FE angles carry the study's one global factor, so both models share it."""
from __future__ import annotations

import json
import time
from dataclasses import replace

import numpy as np
from scipy.optimize import least_squares

from ..material.laws import paper_silicone
from ..plant.geometry import FingerGeometry, initial_design
from ..plant.mechanics import DEFAULT_CALIBRATION, Calibration, bending_angle, geometry_arrays
from .fea_dataset import DATASET
from .fea_table import STUDY, fea_table
from .sweep import to_si, vary

FACTORS = ("k_section", "k_wall", "k_membrane", "k_face")
MIN_PRESSURE = 10e3          # load steps below this carry angles of a few degrees only


def fe_points(table: dict | None = None, dataset=DATASET) -> list[tuple]:
    """FE points (label, geometry, pressure Pa gauge, angle deg): every load step of every study design, then the
    dataset's.
    """
    table = table or (json.loads(STUDY.read_text()) if STUDY.is_file() else fea_table())
    pts = []
    k = table["factor"]
    for r, res in zip(table["rows"], table["results"]):
        label = "base" if vary(initial_design(), r["param"], to_si(r["param"], r["value"])) == initial_design() else r["param"]
        for p, a in zip(res["pressure"], res["angle_deg"]):
            if p >= MIN_PRESSURE:
                pts.append((label, vary(initial_design(), r["param"], to_si(r["param"], r["value"])), p, k * a))
    if dataset is not None and dataset.is_file():
        data = json.loads(dataset.read_text())
        for i, d in enumerate(data["designs"]):
            g = FingerGeometry(**d["geometry"])
            res = d["result"]
            stop = res["contact_pressure"] or float("inf")
            top = -1.0                   # the path starts at 0 Pa
            for p, a in zip(res["pressure"], res["angle_deg"]):
                if p <= top:
                    break                # past the pressure's maximum: the volume-controlled branch
                top = p
                if MIN_PRESSURE <= p <= stop:
                    pts.append((f"sobol{i}", g, p, k * a))
    return pts


def _predict(points, cal: Calibration, law) -> np.ndarray:
    g = geometry_arrays([q[1] for q in points])
    p = np.array([q[2] for q in points])
    return np.degrees(bending_angle(g, p, law, cal))


def fit(points, law=None, start: Calibration = DEFAULT_CALIBRATION) -> Calibration:
    """Least-squares fit of the four factors k_section, k_wall, k_membrane, k_face (in log space) to the points' angles
    (deg); k_contact stays at start's.
    """
    law = law or paper_silicone()
    target = np.array([q[3] for q in points])
    x0 = np.log([getattr(start, f) for f in FACTORS])

    def resid(x):
        cal = replace(start, **dict(zip(FACTORS, np.exp(x))))
        return _predict(points, cal, law) - target

    sol = least_squares(resid, x0, loss="soft_l1", f_scale=5.0, max_nfev=60)
    return replace(start, **dict(zip(FACTORS, np.exp(sol.x))))


def calibrate(table: dict | None = None, law=None) -> dict:
    """Calibration, leave-one-parameter-out CV, the error on each dataset design left out of the fit (errors in deg)
    and speed: a dict of figures.
    """
    law = law or paper_silicone()
    pts = fe_points(table)
    cal = fit(pts, law)
    err_all = _predict(pts, cal, law) - np.array([q[3] for q in pts])
    folds = {}
    for label in sorted({q[0] for q in pts} - {"base"}):
        if label.startswith("sobol"):
            continue
        train = [q for q in pts if q[0] != label]
        test = [q for q in pts if q[0] == label]
        c = fit(train, law, cal)
        e = _predict(test, c, law) - np.array([q[3] for q in test])
        folds[label] = {"median_abs_deg": float(np.median(abs(e))), "max_abs_deg": float(np.max(abs(e))), "points": len(test)}
    held = np.concatenate([[f["max_abs_deg"]] for f in folds.values()]) if folds else np.array([np.nan])
    unseen = []                          # errors on each dataset design, predicted by a fit without it
    for label in sorted({q[0] for q in pts if q[0].startswith("sobol")}):
        c = fit([q for q in pts if q[0] != label], law, cal)
        test = [q for q in pts if q[0] == label]
        unseen += list(_predict(test, c, law) - np.array([q[3] for q in test]))
    designs = [q[1] for q in pts] * max(1, 2000 // max(len(pts), 1))
    t0 = time.perf_counter()
    bending_angle(geometry_arrays(designs), 70e3, law, cal)
    rate = len(designs) / (time.perf_counter() - t0)
    return {"calibration": {f: getattr(cal, f) for f in FACTORS}, "points": len(pts),
            "fit_median_abs_deg": float(np.median(abs(err_all))), "fit_max_abs_deg": float(np.max(abs(err_all))),
            "lopo": folds, "lopo_worst_deg": float(np.max(held)), "designs_per_s": rate,
            "unseen_designs": len({q[0] for q in pts if q[0].startswith("sobol")}), "unseen_points": len(unseen),
            "unseen_median_abs_deg": float(np.median(np.abs(unseen))) if unseen else float("nan"),
            "unseen_max_abs_deg": float(np.max(np.abs(unseen))) if unseen else float("nan")}
