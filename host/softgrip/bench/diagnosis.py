"""Validation of `softgrip diagnose` on synthetic logs with withheld effects, and its speed.

Prints (does not assert): top-1 attribution on single effects, "no significant gap" on no-effect cases,
"unexplained"/low confidence on out-of-library cases, median held-out shrink with the correct effect,
a confusion matrix, and the time to diagnose a 10-minute four-channel 200 Hz log.

The benchmark's cases are case_list(seed=s) for s in BENCH_SEEDS, scored together (128 cases). The diagnosis
was developed on other seeds only (docs/diagnosis.md, "Validation"). Seed 100 was the only benchmark seed in
session 1 and its figures guided session 2's work by class; seed 200 was added in session 2 before it was first
run, as the fresh check."""
from __future__ import annotations

import os
import tempfile
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from . import Figure

CASES_SINGLE = 3       # per in-library effect
CASES_NONE = 10
CASES_OUT = 3          # per out-of-library effect
CASES_TWO = 6
BENCH_SEED = 100
BENCH_SEEDS = (100, 200)


# The benchmark's case labels with their seeds.
def case_list(single=CASES_SINGLE, none=CASES_NONE, out=CASES_OUT, two=CASES_TWO, seed=BENCH_SEED):
    from ..diagnosis.synth.cases import IN_LIBRARY, OUT_OF_LIBRARY
    rng = np.random.default_rng(seed)
    labels = [e for e in IN_LIBRARY for _ in range(single)] + ["none"] * none
    labels += [e for e in OUT_OF_LIBRARY for _ in range(out)]
    pneu = [e for e in IN_LIBRARY if e not in ("creep", "hysteresis", "stiffening", "payload")]
    for _ in range(two):
        a, b = rng.choice(pneu, 2, replace=False)
        labels.append(f"{a}+{b}")
    return [(lab, seed + i) for i, lab in enumerate(labels)]


# Generates one case, diagnoses it, returns what the score needs.
def run_case(item) -> dict:
    from ..diagnosis import diagnose
    from ..diagnosis.synth.cases import draw_case, write_case
    label, seed = item
    case = draw_case(label, seed)
    with tempfile.TemporaryDirectory() as tmp:
        fit, hold = write_case(case, tmp)
        d = diagnose([fit], holdout=[hold])
    truth = label.split("+")
    shrink = None
    for f in d.ranking:
        if f.names[0] == truth[0]:
            shrink = f.vs_base[1]
    return {"label": label, "kind": case.kind, "verdict": d.verdict, "confidence": d.confidence,
            "effects": d.effects, "top": d.ranking[0].names[0] if d.ranking else None, "gap": d.baseline.hold_rms,
            "shrink_correct": shrink, "transfer": d.transfer, "seconds": d.seconds}


# Scores a list of run_case results into figures and a printed confusion matrix.
def score(results: list[dict]) -> list[Figure]:
    single = [r for r in results if r["kind"] == "single"]
    none = [r for r in results if r["kind"] == "none"]
    out = [r for r in results if r["kind"] == "out"]
    two = [r for r in results if r["kind"] == "two"]
    top1 = np.mean([bool(r["effects"]) and r["effects"][0] == r["label"] for r in single]) if single else np.nan
    nogap = np.mean([r["verdict"] == "no significant gap" for r in none]) if none else np.nan
    honest = np.mean([r["verdict"] == "unexplained" or r["confidence"] == "low" for r in out]) if out else np.nan
    both = np.mean([set(r["label"].split("+")) <= set(r["effects"]) for r in two]) if two else np.nan
    shr = [r["shrink_correct"] for r in single if r["shrink_correct"] is not None]
    med = float(np.median(shr)) if shr else np.nan
    print_confusion(results)
    return [
        Figure("diagnosis cases", len(results), "cases", ">= 60", bool(len(results) >= 60)),
        Figure("diagnosis top-1 attribution, single effects", 100 * top1, "%", ">= 90", bool(top1 >= 0.9),
               note=f"{len(single)} cases"),
        Figure("diagnosis 'no significant gap' on no-effect cases", 100 * nogap, "%", ">= 90", bool(nogap >= 0.9),
               note=f"{len(none)} cases"),
        Figure("diagnosis unexplained/low confidence on out-of-library", 100 * honest, "%", ">= 80", bool(honest >= 0.8),
               note=f"{len(out)} cases"),
        Figure("diagnosis median held-out RMS shrink, correct effect", 100 * med, "%", ">= 70", bool(med >= 0.7)),
        Figure("diagnosis both effects found, two-effect cases", 100 * both, "%", note=f"{len(two)} cases"),
    ]


# Prints truth label against the first chosen effect (or the verdict when none was chosen).
def print_confusion(results: list[dict]) -> None:
    rows = sorted({r["label"] if r["kind"] != "two" else "two effects" for r in results})
    cols = sorted({(r["effects"][0] if r["effects"] else r["verdict"]) for r in results})
    short = {c: c[:10] for c in cols}
    print("confusion matrix (rows: hidden effect; columns: first effect named, or the verdict)")
    print(" " * 22 + " ".join(f"{short[c]:>10}" for c in cols))
    for lab in rows:
        sel = [r for r in results if (r["label"] if r["kind"] != "two" else "two effects") == lab]
        cnt = [sum((r["effects"][0] if r["effects"] else r["verdict"]) == c for r in sel) for c in cols]
        print(f"{lab[:21]:<22}" + " ".join(f"{n:>10}" for n in cnt))


# Diagnoses a synthetic 10-minute, 4-channel, 200 Hz log and returns the seconds it took.
def speed() -> tuple[float, str]:
    from ..diagnosis import diagnose
    from ..diagnosis.synth.cases import draw_case, write_log
    case = draw_case("leak", 7)
    case.channels = 4
    case.effects = [(n, 2 if c is not None else None, p) for n, c, p in case.effects]
    with tempfile.TemporaryDirectory() as tmp:
        path = write_log(case, Path(tmp) / "long.csv", 600.0, 99)
        t0 = time.perf_counter()
        d = diagnose([path])
        return time.perf_counter() - t0, f"verdict {d.verdict}, {'+'.join(d.effects) or '-'}"


def run() -> list:
    items = [it for seed in BENCH_SEEDS for it in case_list(seed=seed)]
    t0 = time.perf_counter()
    with Pool(min(2, os.cpu_count() or 1)) as pool:
        results = pool.map(run_case, items, chunksize=1)
    wall = time.perf_counter() - t0
    for seed in BENCH_SEEDS:           # per seed, for the record; the figures below score all cases together
        part = [r for r, (_, s) in zip(results, items) if seed <= s < seed + len(items) // len(BENCH_SEEDS)]
        single = [r for r in part if r["kind"] == "single"]
        out = [r for r in part if r["kind"] == "out"]
        print(f"seed {seed}: top-1 {sum(bool(r['effects']) and r['effects'][0] == r['label'] for r in single)}/"
              f"{len(single)}, no gap {sum(r['verdict'] == 'no significant gap' for r in part if r['kind'] == 'none')}/"
              f"{sum(r['kind'] == 'none' for r in part)}, out of library honest "
              f"{sum(r['verdict'] == 'unexplained' or r['confidence'] == 'low' for r in out)}/{len(out)}")
    figs = score(results)
    figs.append(Figure("diagnosis benchmark wall time", wall, "s", note=f"2 processes, seeds {BENCH_SEEDS}"))
    sec, note = speed()
    figs.append(Figure("diagnose 10-min 4-ch 200 Hz log", sec, "s", "<= 60", bool(sec <= 60.0), note=note))
    return figs
