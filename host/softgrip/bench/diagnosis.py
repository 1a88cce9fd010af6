"""Validation of `softgrip diagnose` on logs with withheld effects from two generators, side by side, and its speed.

- blind: softgrip.blindtruth, an independent generator written from a physics description alone; its seeds
  (BLIND_SEEDS) are never used while developing the diagnosis.
- own: the project's synthetic truth (softgrip.diagnosis.synth), seeds OWN_SEEDS.
Both write one folder per case (fit_*.csv, held_*.csv, model.toml, answer.json); each case is diagnosed as
`softgrip diagnose fit_*.csv --holdout held_*.csv --model model.toml --json`, in two processes.

Prints (does not assert): top-1 attribution on single effects, "no significant gap" on no-effect cases,
"unexplained"/low confidence on out-of-library cases, both effects found in two-effect cases, median held-out
shrink with the correct effect, time per case, and a confusion table per generator.
SOFTGRIP_BENCH_DIAG_CASES=N scores N cases per seed (the own generator's spread evenly over its classes; the
blind generator's n_cases), a subset said in the notes."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from . import Figure

CASES_SINGLE = 2       # per in-library effect (own generator)
CASES_NONE = 6
CASES_OUT = 2          # per out-of-library effect
CASES_TWO = 6
OWN_SEEDS = (100, 200)
BLIND_SEEDS = (9001,)
FOLDER_TIMEOUT = 600.0


def case_list(single=CASES_SINGLE, none=CASES_NONE, out=CASES_OUT, two=CASES_TWO, seed=OWN_SEEDS[0]):
    """The own generator's case labels with their seeds."""
    from ..diagnosis.synth.cases import IN_LIBRARY, OUT_OF_LIBRARY
    rng = np.random.default_rng(seed)
    labels = [e for e in IN_LIBRARY for _ in range(single)] + ["none"] * none
    labels += [e for e in OUT_OF_LIBRARY for _ in range(out)]
    pneu = [e for e in IN_LIBRARY if e not in ("creep", "hysteresis", "stiffening", "payload")]
    for _ in range(two):
        a, b = rng.choice(pneu, 2, replace=False)
        labels.append(f"{a}+{b}")
    return [(lab, seed + i) for i, lab in enumerate(labels)]


def own_generate(seed: int, out_dir: Path, n_cases: int | None = None) -> list[dict]:
    """Writes the own generator's cases for seed under out_dir (the blind generator's layout); returns the answers."""
    from ..diagnosis.synth.cases import draw_case, write_folder
    items = case_list(seed=seed)
    if n_cases is not None and n_cases < len(items):    # an evenly spread subset: every class keeps a share
        items = [items[int(i)] for i in np.linspace(0, len(items) - 1, n_cases).round()]
    return [write_folder(draw_case(label, s), Path(out_dir) / f"case_{i:03d}") for i, (label, s) in enumerate(items)]


def run_folder(answer: dict) -> dict:
    """Diagnoses one case folder through the command line; returns the answer with what the diagnosis said and its wall
    time (s).
    """
    folder = Path(answer["folder"])
    fits, helds = sorted(folder.glob("fit_*.csv")), sorted(folder.glob("held_*.csv"))
    cmd = [sys.executable, "-m", "softgrip", "diagnose", *map(str, fits), "--holdout", *map(str, helds),
           "--model", str(folder / "model.toml"), "--json", "--quiet"]
    t0 = time.perf_counter()
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=FOLDER_TIMEOUT)
    except subprocess.TimeoutExpired:
        return dict(answer, error="timeout", seconds=FOLDER_TIMEOUT)
    sec = time.perf_counter() - t0
    if r.returncode != 0:
        return dict(answer, error=(r.stderr.strip().splitlines() or ["?"])[-1], seconds=sec)
    d = json.loads(r.stdout)
    names = [e["name"] for e in answer["effects"]]
    shrink = next((f["holdout_shrink"] for f in d["ranking"] if names and f["effects"][0]["name"] == names[0]),
                  None)
    logs_s = sum(lg["duration_s"] for lg in d["data"]["logs"])
    return dict(answer, verdict=d["verdict"], confidence=d["confidence"], effects_found=d["effects"],
                shrink_correct=shrink, seconds=sec, log_seconds=logs_s, gap=d["baseline"]["holdout_rms"])


def _first(r: dict) -> str:
    if r.get("error"):
        return "error"
    return r["effects_found"][0] if r["effects_found"] else r["verdict"]


def score(results: list[dict], tag: str, note: str) -> list[Figure]:
    """Figures of one generator's results; prints its confusion table."""
    kind = lambda k: [r for r in results if r["kind"] == k]
    ok = lambda r: not r.get("error")
    single, none, out, two = kind("single"), kind("none"), kind("out"), kind("two")
    top1 = [ok(r) and bool(r["effects_found"]) and r["effects_found"][0] == r["effects"][0]["name"] for r in single]
    nogap = [ok(r) and r["verdict"] == "no significant gap" for r in none]
    honest = [ok(r) and (r["verdict"] == "unexplained" or r["confidence"] == "low") for r in out]
    both = [ok(r) and {e["name"] for e in r["effects"]} <= set(r["effects_found"]) for r in two]
    shr = [r["shrink_correct"] for r in single if ok(r) and r["shrink_correct"] is not None]
    secs = [r["seconds"] for r in results if ok(r)]
    pct = lambda xs: 100.0 * float(np.mean(xs)) if xs else float("nan")
    frac = lambda xs: f"{sum(xs)}/{len(xs)}"
    print_confusion(results, tag)
    errors = [f"{Path(r['folder']).name}: {r['error']}" for r in results if r.get("error")]
    if errors:
        print(f"{tag}: errors: " + "; ".join(errors))
    med = float(np.median(shr)) if shr else float("nan")
    return [
        Figure(f"diagnosis {tag}: top-1, single effects", pct(top1), "%", ">= 90", pct(top1) >= 90.0,
               note=f"{frac(top1)}; {note}"),
        Figure(f"diagnosis {tag}: no gap, no-effect cases", pct(nogap), "%", ">= 90", pct(nogap) >= 90.0,
               note=frac(nogap)),
        Figure(f"diagnosis {tag}: out-of-library unexplained/low", pct(honest), "%", ">= 80", pct(honest) >= 80.0,
               note=frac(honest)),
        Figure(f"diagnosis {tag}: both effects, two-effect cases", pct(both), "%", ">= 50", pct(both) >= 50.0,
               note=frac(both)),
        Figure(f"diagnosis {tag}: median held-out shrink, correct effect", 100.0 * med, "%", ">= 70",
               bool(med >= 0.7), note=f"{len(shr)} cases"),
        Figure(f"diagnosis {tag}: time per case (median)", float(np.median(secs)) if secs else float("nan"), "s",
               "<= 30", bool(secs) and float(np.median(secs)) <= 30.0,
               note=f"max {max(secs):.0f} s, logs {np.median([r.get('log_seconds', 0) for r in results]):.0f} s "
                    f"median per case; 2 cases at once on 2 shared cores" if secs else ""),
    ]


def print_confusion(results: list[dict], tag: str) -> None:
    """Prints hidden effect (rows) against the first effect named or the verdict (columns)."""
    label = lambda r: "two effects" if r["kind"] == "two" else (r["effects"][0]["name"] if r["effects"] else "none")
    rows = sorted({label(r) for r in results})
    cols = sorted({_first(r) for r in results})
    print(f"confusion, {tag} (rows: hidden effect; columns: first effect named, or the verdict)")
    print(" " * 22 + " ".join(f"{c[:10]:>10}" for c in cols))
    for lab in rows:
        sel = [r for r in results if label(r) == lab]
        print(f"{lab[:21]:<22}" + " ".join(f"{sum(_first(r) == c for r in sel):>10}" for c in cols))


def bench_generator(generate, seeds, n_cases: int | None) -> tuple[list[dict], float]:
    """Generates and diagnoses one generator's cases; returns (results, wall seconds)."""
    with tempfile.TemporaryDirectory() as tmp:
        answers = []
        for seed in seeds:
            answers += generate(seed, Path(tmp) / f"seed_{seed}", n_cases)
        t0 = time.perf_counter()
        with Pool(min(2, os.cpu_count() or 1)) as pool:
            results = pool.map(run_folder, answers, chunksize=1)
        return results, time.perf_counter() - t0


def speed() -> Figure:
    """Diagnoses one own case with 3 min of logs (120 s fitting, 60 s held out; two channels, a leak on one), alone; the
    figure is its wall time, s.
    """
    from ..diagnosis.synth.cases import draw_case, write_folder
    case = draw_case("leak", 7)
    case.channels = 2
    case.effects = [(n, 1 if c is not None else None, p) for n, c, p in case.effects]
    with tempfile.TemporaryDirectory() as tmp:
        r = run_folder(write_folder(case, Path(tmp) / "speed", fit_seconds=120.0, hold_seconds=60.0))
    found = r.get("error") or f"{r['verdict']}, {'+'.join(r['effects_found']) or '-'}"
    return Figure("diagnosis: case of 3 min of logs (2 ch, leak), wall", r["seconds"], "s", "<= 30",
                  r["seconds"] <= 30.0, note=f"{found}; 2 workers on 2 shared cores, CLI start included")


def run() -> list:
    """Figures of the diagnosis on the blind generator's cases (when installed) and the own generator's, and its speed.
    """
    n = os.environ.get("SOFTGRIP_BENCH_DIAG_CASES")
    n_cases = int(n) if n else None
    subset = f"subset of {n_cases} cases per seed" if n_cases else "all cases"
    figs = []
    try:
        from ..blindtruth import generate as blind_generate
    except ImportError:
        blind_generate = None
        print("diagnosis bench: softgrip.blindtruth is not installed; only the own generator is scored")
    if blind_generate is not None:
        res, wall = bench_generator(blind_generate, BLIND_SEEDS, n_cases)
        figs += score(res, "blind", f"seeds {BLIND_SEEDS}, {subset}, {len(res)} cases, {wall:.0f} s wall")
    res, wall = bench_generator(own_generate, OWN_SEEDS, n_cases)
    figs += score(res, "own", f"seeds {OWN_SEEDS}, {subset}, {len(res)} cases, {wall:.0f} s wall")
    figs.append(speed())
    return figs
