"""Design-model speed: 1000 quasi-static designs in one vectorised call, against a per-design loop."""
from __future__ import annotations

import time

import numpy as np

from . import Figure
from ..design.sweep import angles_deg, vary
from ..plant.geometry import MM, initial_design


def run() -> list[Figure]:
    base = initial_design()
    widths = np.linspace(14, 22, 1000) * MM
    designs = [vary(base, "W", w) for w in widths]
    start = time.perf_counter()
    angles_deg(designs, 70e3)
    vec = time.perf_counter() - start
    start = time.perf_counter()
    for d in designs[:50]:
        angles_deg([d], 70e3)
    loop = (time.perf_counter() - start) * 1000 / 50
    return [Figure("1000 quasi-static designs (vectorised)", round(vec, 4), "s", "<= 1", vec <= 1.0,
                   f"one design per call: {loop:.2f} s per 1000 ({loop / vec:.0f}x slower)")]
