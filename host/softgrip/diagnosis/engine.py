"""`diagnose`: baseline replay, single-effect fits, the pair search, verdict."""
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
from .fitting import PHASE_ROUNDS, Fitted, fit
from .logdata import LogData, load
from .summary import summary
from .verdict import PAIR_GAIN, WEAK_BLOCKS, FLOOR_RATIO, grade, significant, transfer_fails
from .where import breakdown

PAIR_PARTNERS = 5      # the best single effect is paired with each of the next this many significant ones
PAIR_SCREEN_NFEV = 3   # least-squares evaluations of a pair's screening fit (local, from the singles' values)
PAIR_REFITS = 2        # pairs refitted in full after the screen, the best screened first


@dataclass
class Diagnosis:
    """The result of a diagnosis: verdict, confidence, chosen effects, the fitted baseline, choice and ranking, where
    the gap lies before and after, transfer figure and run time (s).
    """
    verdict: str                    # "no significant gap", "explained", "partly explained", "unexplained"
    confidence: str                 # "high", "medium", "low"
    effects: list                   # chosen effect names (the stronger first)
    baseline: Fitted
    chosen: Fitted | None
    ranking: list                   # single-effect Fitted, best first
    skipped: dict                   # candidate -> why it was not tried
    where_before: dict
    where_after: dict | None
    dataset: Dataset = field(repr=False)
    transfer: float | None = None   # chosen model's held-out RMS / its RMS when refitted on the held-out data
    seconds: float = 0.0
    pairs: list = field(default_factory=list)   # pair fits tried, best first
    notes: list = field(default_factory=list)   # what limits the verdict (e.g. a weak test on short data)
    summary: str = ""

    def to_dict(self) -> dict:
        """The diagnosis as a JSON-ready dict (softgrip.diagnosis.jsonout)."""
        from .jsonout import to_dict
        return to_dict(self)


_DS = None             # the dataset the worker processes inherit (fork)


# Runs one fit job on the inherited dataset.
def _fit_job(job) -> Fitted:
    return _fit_job_on(_DS, job)


# Fits jobs, in `workers` forked processes when that helps (never inside a daemonic worker itself), the dearest
# first (_cost) so that the workers finish together; calls tick(done, total) after each job.
def _fit_all(ds: Dataset, jobs: list, workers: int, tick=None) -> list:
    global _DS
    workers = min(workers, len(jobs))
    out = [None] * len(jobs)
    if workers <= 1 or multiprocessing.current_process().daemon or "fork" not in multiprocessing.get_all_start_methods():
        for i, job in enumerate(jobs):
            out[i] = _fit_job_on(ds, job)
            tick and tick(i + 1, len(jobs))
        return out
    n_active = int(ds.active.sum())
    order = sorted(range(len(jobs)), key=lambda i: -_cost(jobs[i][0], n_active))
    _DS = ds
    try:
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            for n, (i, f) in enumerate(pool.imap_unordered(_indexed_job, [(i, jobs[i]) for i in order])):
                out[i] = f
                tick and tick(n + 1, len(jobs))
    finally:
        _DS = None
    return out


# Runs one fit job (candidates, start values, free_from, phases[, extra fit keywords]) on the dataset ds.
def _fit_job_on(ds: Dataset, job) -> Fitted:
    cands, start, free_from, phases, *extra = job
    return fit(ds, cands, start, free_from=free_from, phases=phases, **(extra[0] if extra else {}))


def _indexed_job(item):
    i, job = item
    return i, _fit_job(job)


# Rough count of the replays a fit of these candidates costs: the plant parameters' Jacobian columns over the first
# round's evaluations, more with the phase refits of a retiming candidate, and the plant start points per channel.
# Output effects reuse cached replays.
def _cost(cands, n_active: int) -> float:
    plant = [c for c in cands if c.kind == "plant"]
    if not plant:
        return 0.0
    rounds = 1.0 + 0.6 * PHASE_ROUNDS if any(c.retime for c in cands) else 1.0
    return (1 + sum(len(c.params) for c in plant)) * 10 * rounds + sum(len(c.starts) for c in plant) * n_active


def diagnose(logs, holdout=None, config: PlantConfig | None = None, fit_seconds: float = 60.0,
             workers: int | None = None, candidates=None, progress=None) -> Diagnosis:
    """Diagnoses fitting logs (paths or LogData) against the plant config, scoring on holdout logs or segments.
    fit_seconds: seconds (s) of each log the fits replay; workers: processes for the candidate fits (default: up to
    2, the cores the speed target names); candidates: names to try (default: the whole library); progress:
    callable(str) for progress lines.
    """
    t0 = time.perf_counter()
    say = progress or (lambda text: None)
    cfg = config or PlantConfig()
    fit_logs = [lg if isinstance(lg, LogData) else load(lg) for lg in logs]
    hold_logs = [lg if isinstance(lg, LogData) else load(lg) for lg in (holdout or [])]
    if not fit_logs:
        raise SoftgripError("diagnose needs at least one log")
    say(f"{len(fit_logs) + len(hold_logs)} log(s), {sum(lg.duration for lg in fit_logs + hold_logs):.0f} s: "
        "nominal replay, nuisance and floor")
    ds = Dataset(fit_logs, hold_logs, cfg, fit_seconds=fit_seconds)
    if not ds.active.any():
        raise SoftgripError("no channel's valve was ever opened in these logs: nothing to diagnose")
    if not any(e.fit.any() for e in ds.entries) or not any(e.hold.any() for e in ds.entries):
        raise SoftgripError("the logs are too short to split into fitting and held-out data")
    base = fit(ds, [])
    if not np.isfinite(base.hold_rms) or not np.isfinite(base.fit_rms):
        raise SoftgripError("no usable rows: every fitting or held-out row lacks a measured signal")
    notes = []
    n_blocks = len(base.hold_blocks)
    if n_blocks < WEAK_BLOCKS:
        notes.append(f"held-out data of {ds.hold_seconds:.1f} s give {n_blocks} blocks of {ds.block:g} s: the "
                     "significance test is weak (a real effect may be left unexplained); longer held-out data "
                     "would decide it")
    where_before = breakdown(ds, [], base.phases)
    workers = min(2, os.cpu_count() or 1) if workers is None else max(1, int(workers))
    tried, skipped = [], {}
    for cand in library(cfg):
        if candidates is not None and cand.name not in candidates:
            continue
        if not [s for s in cand.signals if ds.has[s]]:
            skipped[cand.name] = f"needs a logged {' or '.join(cand.signals)} signal"
            continue
        if int(ds.active.sum()) < cand.min_channels:
            skipped[cand.name] = f"needs {cand.min_channels} active channels"
            continue
        tried.append(cand)
    tried.sort(key=lambda c: c.kind != "plant")   # plant effects first: the ranking's order among equal scores
    say(f"nominal held-out residual {base.hold_rms:.2f} floors; fitting {len(tried)} candidates")
    singles = _fit_all(ds, [([c], None, 0, None) for c in tried], workers,
                       lambda n, tot: say(f"  candidate {n}/{tot}"))
    for f in singles:
        f.vs_base = significant(base, f)
    singles.sort(key=lambda f: f.score)
    gap = base.hold_rms
    best = singles[0] if singles else None
    chosen, transfer, pairs = None, None, []
    if gap > FLOOR_RATIO and best is not None and best.vs_base[0]:
        chosen = best
        if best.hold_rms > FLOOR_RATIO:
            pairs = _pairs(ds, singles, workers, say)
            for pf in pairs:
                if significant(best, pf)[0] and pf.hold_rms <= (1.0 - PAIR_GAIN) * best.hold_rms:
                    chosen = pf
                    break
        chosen.vs_base = significant(base, chosen)
    runner = singles[1].score if len(singles) > 1 else np.inf
    verdict, conf = grade(gap, None if chosen is None else chosen.hold_rms,
                          bool(best is not None and runner > best.score * 1.05))
    if chosen is not None:
        say("transfer check")
        refit = fit(ds, chosen.candidates, chosen.values, max_nfev=3, phases=chosen.phases, role="hold", local=True)
        transfer = chosen.hold_rms / max(refit.hold_rms, 1e-12)
        if transfer_fails(transfer, chosen.hold_rms):
            conf = "low"
    where_after = breakdown(ds, chosen.model, chosen.phases) if chosen else None
    d = Diagnosis(verdict, conf, chosen.names if chosen else [], base, chosen, singles, skipped, where_before,
                  where_after, ds, transfer, time.perf_counter() - t0, pairs, notes)
    d.summary = summary(d)
    say(f"done in {d.seconds:.1f} s")
    return d


# Pairs fitted jointly from the singles' values, best first: the best significant single effect with each of the
# next PAIR_PARTNERS, and the second with the third (the best single may be a compromise between two effects).
# Every pair is screened by a short local fit from the singles' values (the phases of its retiming member, if
# any); the PAIR_REFITS best screened are then fitted in full (start points, phase refits) and returned.
def _pairs(ds: Dataset, singles: list, workers: int, say) -> list:
    pool = [f for f in singles if f.vs_base[0]][:PAIR_PARTNERS + 1]
    combos = [(pool[0], b) for b in pool[1:]] + ([(pool[1], pool[2])] if len(pool) > 2 else [])
    if not combos:
        return []
    starts = [(a.candidates + b.candidates, a.values + b.values, 0, _retimed(a, b).phases) for a, b in combos]
    say(f"screening {len(starts)} pairs of effects")
    screen = _fit_all(ds, [j + ({"max_nfev": PAIR_SCREEN_NFEV, "local": True},) for j in starts], workers,
                      lambda n, tot: say(f"  pair {n}/{tot}"))
    best = sorted(range(len(starts)), key=lambda i: screen[i].score)[:PAIR_REFITS]
    say(f"fitting the best {len(best)} pairs in full")
    out = _fit_all(ds, [starts[i] for i in best], workers, lambda n, tot: say(f"  pair {n}/{tot}"))
    return sorted(out, key=lambda f: f.score)


# The member of a pair whose fit moved the PWM phases (a retiming candidate), else the first.
def _retimed(a: Fitted, b: Fitted) -> Fitted:
    return b if any(c.retime for c in b.candidates) and not any(c.retime for c in a.candidates) else a
