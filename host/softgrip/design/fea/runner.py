"""Many FE analyses at once: cached per design, run in local processes (default) or on a Dask cluster
(dask.distributed, `scheduler="tcp://HOST:8786"`), with a progress callback as each one finishes."""
from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor, as_completed

from ...material.laws import law_from_dict, law_to_dict, paper_silicone
from ...plant.geometry import FingerGeometry
from .analysis import DEFAULT_H, DEFAULT_KAPPA_RATIO, FEInputError, FEResult, analyse
from .cache import Cache, key
from .solver import ConvergenceError


class FEJobError(RuntimeError):
    """An analysis of the study failed (bad design or no convergence); nothing of it is cached."""


# Raises FEInputError for a law the FE cannot start from (a non-positive initial shear modulus).
def check_law(law) -> None:
    if not law.shear_modulus > 0:
        raise FEInputError(f"material law {law.name!r} is unstable: initial shear modulus {law.shear_modulus:g} Pa "
                           "must be positive")


# One analysis from plain data (what a worker process receives); returns the result dict or {"error": ...}.
def run_one(geom: dict, pressure: float, law: dict, h: float, kappa_ratio: float, options: dict) -> dict:
    try:
        check_law(law_from_dict(law))
        res, _, _ = analyse(FingerGeometry(**geom), pressure, law_from_dict(law), h=h, kappa_ratio=kappa_ratio,
                            **options)
    except (FEInputError, ConvergenceError) as exc:
        return {"error": str(exc)}
    return res.as_dict()


# Results (FEResult per design, in order) of the designs at `pressure`; cached ones are not rerun.
# A failed design raises FEJobError after the others finish, or with skip_failed is None in the list (and
# (index, message) goes to `failures`).
def run_designs(designs, pressure: float, law=None, h: float = DEFAULT_H, kappa_ratio: float = DEFAULT_KAPPA_RATIO,
                options: dict | None = None, scheduler: str | None = None, workers: int | None = None,
                cache: Cache | None = None, progress=None, skip_failed: bool = False, failures: list | None = None) -> list[FEResult]:
    law = law or paper_silicone()
    options = dict(options or {})
    cache = cache or Cache()
    keys = [key(d, law, h, kappa_ratio, pressure, options) for d in designs]
    out: list = [None] * len(designs)
    todo = []
    for i, k in enumerate(keys):
        hit = cache.get(k)
        if hit is not None:
            out[i] = FEResult.from_dict(hit)
        else:
            todo.append(i)
    done = len(designs) - len(todo)
    if progress:
        progress(done, len(designs), None)
    args = [(designs[i].as_dict(), pressure, law_to_dict(law), h, kappa_ratio, options) for i in todo]
    errors = []

    def finish(i, d):
        nonlocal done
        done += 1
        if "error" in d:
            errors.append(f"design {i + 1}: {d['error']}")
            if failures is not None:
                failures.append((i, d["error"]))
        else:
            cache.put(keys[i], d)
            out[i] = FEResult.from_dict(d)
        if progress:
            progress(done, len(designs), out[i])

    if todo and scheduler:
        from distributed import Client, as_completed as dask_completed
        with Client(scheduler) as client:
            futures = {client.submit(run_one, *a, pure=False): i for i, a in zip(todo, args)}
            for fut in dask_completed(list(futures)):
                finish(futures[fut], fut.result())
    elif todo:
        n = max(1, min(workers or os.cpu_count() or 1, len(todo)))
        if n == 1:
            for i, a in zip(todo, args):
                finish(i, run_one(*a))
        else:
            with ProcessPoolExecutor(max_workers=n) as pool:
                futures = {pool.submit(run_one, *a): i for i, a in zip(todo, args)}
                for fut in as_completed(futures):
                    finish(futures[fut], fut.result())
    if errors and not skip_failed:
        raise FEJobError("; ".join(errors))
    return out
