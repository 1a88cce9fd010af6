"""The JSON form of a Diagnosis (schema in docs/diagnosis.md, "JSON output")."""
from __future__ import annotations

import numpy as np

SCHEMA = "softgrip-diagnosis/2"


def _plain(v):
    if isinstance(v, np.ndarray):
        return [_plain(x) for x in v.tolist()]
    if isinstance(v, (np.floating, float)):
        return None if not np.isfinite(v) else float(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def fitted_dict(f, ds) -> dict:
    """One fitted model: effects, parameters (per channel lists, with their units), RMS and shrink against the baseline.
    """
    sig, shrink, p = f.vs_base
    effects = []
    for cand, vals in f.model:
        params = {}
        for prm in cand.params:
            v = vals[prm.name]
            params[prm.name] = {"value": v if prm.scope == "global" else
                                [float(v[c]) if ds.active[c] else None for c in range(ds.channels)],
                                "unit": prm.unit, "neutral": prm.neutral, "bounds": [prm.lo, prm.hi]}
        effects.append({"name": cand.name, "subsystem": cand.subsystem, "parameters": params})
    return {"effects": effects, "fit_rms": f.fit_rms, "holdout_rms": f.hold_rms,
            "holdout_shrink": shrink, "significance_p": p, "significant": sig, "free_parameters": f.n_free,
            "score": f.score, "evaluations": f.evaluations}


def to_dict(d) -> dict:
    """A Diagnosis as a JSON-ready dict (schema, verdict, floor in Pa and rad, data, models); RMS figures in noise-floor
    units.
    """
    ds = d.dataset
    out = {
        "schema": SCHEMA,
        "verdict": d.verdict,
        "confidence": d.confidence,
        "effects": d.effects,
        "units": "RMS figures are in noise-floor units (residual RMS / floor) unless a unit is named",
        "floor": {"pressure_Pa": ds.floor["pressure"], "angle_rad": ds.floor["angle"],
                  "supply_Pa": ds.floor["supply"], "noise": ds.noise},
        "data": {"split": ds.split, "channels": ds.channels, "active_channels": [int(c) + 1 for c in
                                                                                  np.flatnonzero(ds.active)],
                 "signals": [s for s, ok in ds.has.items() if ok],
                 "logs": [{"name": e.log.name, "rows": len(e.log.time), "duration_s": e.log.duration,
                           "fit_rows": int(e.fit.sum()), "holdout_rows": int(e.hold.sum()),
                           "pwm_phase_ms": [int(p) for p in e.nuis0.phase],
                           "supply_at_start_Pa": float(e.nuis0.supply0), "notes": e.log.notes}
                          for e in ds.entries]},
        "baseline": {"fit_rms": d.baseline.fit_rms, "holdout_rms": d.baseline.hold_rms},
        "chosen": fitted_dict(d.chosen, ds) if d.chosen else None,
        "transfer_ratio": d.transfer,
        "pairs": [fitted_dict(f, ds) for f in d.pairs],
        "significance": {"holdout_s": ds.hold_seconds, "block_s": ds.block,
                         "blocks": len(d.baseline.hold_blocks), "weak": bool(d.notes)},
        "notes": d.notes,
        "ranking": [fitted_dict(f, ds) for f in d.ranking],
        "skipped": d.skipped,
        "where": {"before": d.where_before, "after": d.where_after},
        "seconds": d.seconds,
    }
    return _plain(out)
