"""The paper's study (seed 2.1, Tables 1-6 at 0.07 MPa about the initial design) run on the FE model.

At most one global factor is fitted, on the initial design point alone: a scale on the FE angle,
k = 210.3 / FE(initial). Tables 1, 2, 4, 5 are compared; Tables 3 (a) and 6 (x) are predictions."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..plant.geometry import initial_design
from .fea import COARSE_H, run_designs
from .paper_tables import BASELINE_ANGLE, GIVEN, PRESSURE, TRENDS, WITHHELD
from .sweep import to_si, vary

TABLE_H = COARSE_H     # element size of the study (see docs/plant.md for the mesh study)
STUDY = Path(__file__).resolve().parent / "data" / "fea_study.json"   # the study's FE results, kept in the repo


def study_points() -> list[tuple]:
    """(param, table, value, paper deg or None) for every point of the six sweeps, given tables first; values in the
    paper's units (mm for lengths).
    """
    pts = [(p, t, v, a) for p, (t, _u, vals, angles) in GIVEN.items() for v, a in zip(vals, angles)]
    pts += [(p, t, v, None) for p, (t, _u, vals) in WITHHELD.items() for v in vals]
    return pts


def save_study(table: dict, path: Path = STUDY) -> None:
    """Writes the study (fea_table's dict) to the repo's dataset file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(table, indent=1))


def fea_table(h: float = TABLE_H, scheduler=None, workers=None, cache=None, progress=None, law=None) -> dict:
    """Runs (or reads from the cache) every study design at the paper's 0.07 MPa gauge with element size h (m); returns
    rows (angles in deg) and the fitted factor.
    """
    pts = study_points()
    designs = [vary(initial_design(), p, to_si(p, v)) for p, _t, v, _a in pts]
    uniq, index = [], []
    for d in designs:
        if d not in uniq:
            uniq.append(d)
        index.append(uniq.index(d))
    results = run_designs(uniq, PRESSURE, law=law, h=h, options={"blocked": False}, scheduler=scheduler,
                          workers=workers, cache=cache, progress=progress)
    raw = [results[i].angle for i in index]
    base = results[uniq.index(initial_design())].angle
    factor = BASELINE_ANGLE / base
    rows = []
    for (p, t, v, a), r, i in zip(pts, raw, index):
        res = results[i]
        rows.append({"param": p, "table": t, "value": v, "paper_deg": a, "fe_raw_deg": r, "fe_deg": r * factor,
                     "error_deg": None if a is None else r * factor - a,
                     "contact_kpa": None if res.contact_pressure is None else res.contact_pressure / 1e3,
                     "contact_kind": res.contact_kind})
    errs = [abs(r["error_deg"]) for r in rows if r["error_deg"] is not None]
    spans, signs = {}, {}
    for p in TRENDS:
        vals = [r["fe_deg"] for r in rows if r["param"] == p]
        spans[p] = vals[-1] - vals[0]
        signs[p] = int(np.sign(spans[p])) == TRENDS[p]
    return {"factor": factor, "fe_initial_deg": base, "rows": rows, "results": [results[i].as_dict() for i in index], "mae_deg": float(np.mean(errs)),
            "max_error_deg": float(np.max(errs)), "spans_deg": spans, "trend_signs_ok": signs, "h": h}
