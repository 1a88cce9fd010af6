"""Plant speed: batch replay in the C kernel (1 and 4 channels at 1 kHz) against the pure-Python
reference in the same run, and the per-call rate of Plant.step (Python call overhead included)."""
from __future__ import annotations

import time

import numpy as np

from . import Figure
from ..plant import Plant, PlantConfig


def _inputs(n_ch, seconds, dt=1e-3):
    n = int(seconds / dt)
    t = np.arange(n) * dt
    rng = np.random.default_rng(0)
    valves = np.repeat(rng.random((n // 20 + 1, n_ch)) < 0.5, 20, axis=0)[:n]
    return t, valves, np.ones(n)


# Real-time factor of replaying `seconds` of 1 kHz inputs on n_ch channels with the given kernel
# (best of `repeats` runs: the machine is shared, and the fastest run is the least disturbed one).
def _replay_factor(n_ch, seconds, kernel, repeats=3, rig: dict | None = None):
    cfg = PlantConfig.from_dict({**(rig or {}), "channels": n_ch})
    t, v, p = _inputs(n_ch, seconds)
    best = float("inf")
    for _ in range(repeats):
        plant = Plant(cfg, kernel=kernel)
        start = time.perf_counter()
        plant.replay(t, v, p)
        best = min(best, time.perf_counter() - start)
    return seconds / best


def run() -> list[Figure]:
    """Figures of the simulated plant: replay speed (x real time) of the C kernel at 1 kHz on 1 and 4 channels, against
    the pure-Python reference, with the energy chamber and regulated supply, and of Plant.step calls.
    """
    figs = []
    py1 = _replay_factor(1, 1.0, "python")
    c1 = _replay_factor(1, 30.0, "c")
    figs.append(Figure("plant replay, 1 channel at 1 kHz (C kernel)", round(c1), "x real time", ">= 2000",
                       c1 >= 2000, f"pure-Python reference {py1:.0f}x ({c1 / py1:.0f}x slower)"))
    py4 = _replay_factor(4, 0.5, "python")
    c4 = _replay_factor(4, 30.0, "c")
    figs.append(Figure("plant replay, 4 channels at 1 kHz (C kernel)", round(c4), "x real time", ">= 500",
                       c4 >= 500, f"pure-Python reference {py4:.0f}x ({c4 / py4:.0f}x slower)"))
    rig = {"chamber": {"law": "energy"}, "supply": {"kind": "regulated"}}
    c4r = _replay_factor(4, 30.0, "c", rig=rig)
    figs.append(Figure("plant replay, 4 channels, energy chamber + regulated supply", round(c4r), "x real time",
                       ">= 500", c4r >= 500, f"{c4r / c4:.2f}x the default rig's rate in this run"))
    plant = Plant()
    v = np.array([True, False, True, False])
    n = 20000
    start = time.perf_counter()
    for _ in range(n):
        plant.step(1e-3, v, 1.0)
    rate = n / (time.perf_counter() - start)
    start = time.perf_counter()
    for _ in range(n):
        plant.hold_bits(1e-3, 0b0101, 1.0)
        plant.read()
    rate_bits = n / (time.perf_counter() - start)
    figs.append(Figure("Plant.step calls, 4 channels, 1 ms steps", round(rate), "steps/s", "",
                       None, f"hold_bits + read (the lockstep driver's calls) {rate_bits:.0f}/s",
                       f"= {rate / 1000:.0f}x real time per call"))
    return figs
