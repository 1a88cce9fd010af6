"""`diagnose`: baseline replay, single-effect fits, forward selection, verdict."""
from __future__ import annotations

import multiprocessing
import os
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import SoftgripError
from ..plant import PlantConfig
from .candidates import library
from .dataset import Dataset
from .fitting import Fitted, fit, significant
from .logdata import LogData, load
from .where import breakdown

FLOOR_RATIO = 1.5      # held-out RMS within this many noise floors = at the floor
MAX_EFFECTS = 3
SECOND_TRIES = 2       # how many runners-up forward selection tries as the next effect
TRANSFER_MAX = 1.25    # held-out RMS with the fitted parameters / with parameters refitted on the held-out data


@dataclass
class Diagnosis:
    verdict: str                    # "no significant gap", "explained", "partly explained", "unexplained"
    confidence: str                 # "high", "medium", "low"
    effects: list                   # chosen effect names, in order of selection
    baseline: Fitted
    chosen: Fitted | None
    ranking: list                   # single-effect Fitted, best first
    skipped: dict                   # candidate -> why it was not tried
    where_before: dict
    where_after: dict | None
    dataset: Dataset = field(repr=False)
    transfer: float | None = None   # chosen model's held-out RMS / its RMS when refitted on the held-out data
    seconds: float = 0.0
    summary: str = ""

    def to_dict(self) -> dict:
        from .jsonout import to_dict
        return to_dict(self)


_DS = None             # the dataset the worker processes inherit (fork)


# Runs one fit job (candidates, start values, free_from, phases) on the inherited dataset.
def _fit_job(job) -> Fitted:
    cands, start, free_from, phases = job
    return fit(_DS, cands, start, free_from=free_from, phases=phases)


# Fits jobs, in `workers` forked processes when that helps (never inside a daemonic worker itself).
def _fit_all(ds: Dataset, jobs: list, workers: int) -> list:
    global _DS
    workers = min(workers, len(jobs))
    if workers <= 1 or multiprocessing.current_process().daemon or "fork" not in multiprocessing.get_all_start_methods():
        return [fit(ds, c, st, free_from=ff, phases=ph) for c, st, ff, ph in jobs]
    _DS = ds
    try:
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            return pool.map(_fit_job, jobs, chunksize=1)
    finally:
        _DS = None


# Plant candidates cost a replay per evaluation: start them first so the workers finish together.
def _cost_order(cand) -> int:
    return 0 if cand.kind == "plant" else 1


# Diagnoses fitting logs (paths or LogData) against the plant config, scoring on holdout logs or segments.
# workers: processes for the candidate fits (default: up to 2, the cores the speed target names).
def diagnose(logs, holdout=None, config: PlantConfig | None = None, fit_seconds: float = 60.0,
             workers: int | None = None) -> Diagnosis:
    t0 = time.perf_counter()
    cfg = config or PlantConfig()
    fit_logs = [lg if isinstance(lg, LogData) else load(lg) for lg in logs]
    hold_logs = [lg if isinstance(lg, LogData) else load(lg) for lg in (holdout or [])]
    if not fit_logs:
        raise SoftgripError("diagnose needs at least one log")
    try:
        ds = Dataset(fit_logs, hold_logs, cfg, fit_seconds=fit_seconds)
    except ValueError as exc:
        raise SoftgripError(str(exc)) from None
    if not ds.active.any():
        raise SoftgripError("no channel's valve was ever opened in these logs: nothing to diagnose")
    if not any(e.fit.any() for e in ds.entries) or not any(e.hold.any() for e in ds.entries):
        raise SoftgripError("the logs are too short to split into fitting and held-out data")
    base = fit(ds, [])
    where_before = breakdown(ds, [], base.phases)
    workers = min(2, os.cpu_count() or 1) if workers is None else max(1, int(workers))
    tried, skipped = [], {}
    for cand in library(cfg):
        if not [s for s in cand.signals if ds.has[s]]:
            skipped[cand.name] = f"needs a logged {' or '.join(cand.signals)} signal"
            continue
        tried.append(cand)
    tried.sort(key=_cost_order)
    singles = _fit_all(ds, [([c], None, 0, None) for c in tried], workers)
    singles.sort(key=lambda f: f.score)
    gap = base.hold_rms
    best = singles[0] if singles else None
    sig = significant(base, best)[0] if best else False
    chosen, transfer = None, None
    if gap <= FLOOR_RATIO:
        verdict, conf = "no significant gap", "high" if gap <= 1.0 else "medium"
    elif not sig:
        verdict, conf = "unexplained", "low"
    else:
        chosen = best
        while chosen.hold_rms > FLOOR_RATIO and len(chosen.candidates) < MAX_EFFECTS:
            tries = [f for f in singles if f.names[0] not in chosen.names][:SECOND_TRIES]
            nxt = _fit_all(ds, [(chosen.candidates + t.candidates, chosen.values + t.values,
                                 len(chosen.candidates), chosen.phases) for t in tries], workers)
            nxt = [f for f in nxt if significant(chosen, f)[0]]
            if not nxt:
                break
            chosen = min(nxt, key=lambda f: f.score)
        shrink = 1.0 - chosen.hold_rms / gap
        runner = singles[1].score if len(singles) > 1 else np.inf
        clear = runner > singles[0].score * 1.05
        if (chosen.hold_rms <= FLOOR_RATIO * 1.5 and shrink >= 0.5) or shrink >= 0.8:
            verdict, conf = "explained", "high" if clear else "medium"
        elif shrink >= 0.6:
            verdict, conf = "explained", "medium"
        else:
            verdict, conf = "partly explained", "low"
        # transfer check: an effect of the library has the same parameters in every log; when the held-out
        # data want clearly different ones (a drift, an effect outside the library), confidence is low
        refit = fit(ds, chosen.candidates, chosen.values, max_nfev=3, phases=chosen.phases, role="hold", local=True)
        transfer = chosen.hold_rms / max(refit.hold_rms, 1e-12)
        if transfer > TRANSFER_MAX and chosen.hold_rms > FLOOR_RATIO:
            conf = "low"
    where_after = breakdown(ds, chosen.model, chosen.phases) if chosen else None
    d = Diagnosis(verdict, conf, chosen.names if chosen else [], base, chosen, singles, skipped, where_before,
                  where_after, ds, transfer, time.perf_counter() - t0)
    from .summary import summary
    d.summary = summary(d)
    return d
