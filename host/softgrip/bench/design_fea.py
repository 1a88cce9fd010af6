"""FE figures: CPU time of one design at the default mesh (one core), of the coarse CI mesh, and the
speed-up of 2 Dask workers over 1 on the same small study in the same run."""
from __future__ import annotations

import tempfile
import time

from . import Figure
from ..design.fea import COARSE_H, DEFAULT_H, Cache, analyse, run_designs
from ..plant.geometry import MM, final_design


def _cpu(geom, p, h):
    t0 = time.process_time()
    w0 = time.perf_counter()
    res, _, _ = analyse(geom, p, h=h, blocked=False)
    return time.process_time() - t0, time.perf_counter() - w0, res


def _warm() -> bool:
    import softgrip.design.fea.runner  # noqa: F401  (imports scikit-fem, scipy on the worker)
    return True


# Wall time of the designs on a fresh LocalCluster of `workers` processes (imports warmed up first).
def _dask_wall(designs, workers) -> float:
    from distributed import Client, LocalCluster
    with tempfile.TemporaryDirectory() as d, LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                          dashboard_address=None) as cluster:
        with Client(cluster.scheduler_address) as client:
            client.run(_warm)
        t0 = time.perf_counter()
        run_designs(designs, 70e3, h=COARSE_H, options={"blocked": False}, scheduler=cluster.scheduler_address,
                    cache=Cache(d))
        return time.perf_counter() - t0


def run() -> list[Figure]:
    """Figures of the finite-element analysis: CPU time (s) of the final and a coarse design at 70 kPa, and the speed-up
    of 2 Dask workers over 1.
    """
    figs = []
    geom = final_design()
    cpu, wall, res = _cpu(geom, 70e3, DEFAULT_H)
    figs.append(Figure("FE final design, default mesh, 70 kPa (CPU)", round(cpu, 1), "s", "<= 120", cpu <= 120,
                       note=f"{res.elements} hex, {res.dofs} dofs, {res.angle:.1f} deg, wall {wall:.0f} s on the shared machine"))
    cpu, wall, res = _cpu(geom.with_(n_airbags=2), 70e3, COARSE_H)
    figs.append(Figure("FE coarse-mesh test design, 70 kPa (CPU)", round(cpu, 1), "s", "<= 60", cpu <= 60,
                       note=f"{res.elements} hex, wall {wall:.0f} s"))
    small = [geom.with_(n_airbags=2, airbag_depth=d * MM) for d in (7, 8, 9, 10)]
    one = _dask_wall(small, 1)
    two = _dask_wall(small, 2)
    import os
    load = os.getloadavg()[0]
    figs.append(Figure("FE study speed-up, 2 Dask workers over 1", round(one / two, 2), "x", "> 1", one / two > 1,
                       baseline=f"1 worker {one:.1f} s, 2 workers {two:.1f} s (4 designs, wall time)",
                       note=f"load average {load:.1f} on {os.cpu_count()} cores: above the core count the 2nd worker finds no free core"))
    return figs
