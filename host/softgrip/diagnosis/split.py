"""Which rows of which log fit the model and which score it, and which rows carry no evidence (warm-up, the
instants after a duty jump, missing measurements)."""
from __future__ import annotations

import numpy as np
from scipy.ndimage import uniform_filter1d

from ..firmware_rules import TICK
from .logdata import LogData

WARMUP = 0.5          # s at the start of each log left out (the replay starts at rest)
JUMP_WINDOW = 0.015   # s after a duty jump to/from 0 or 1 left out (there the timing linearisation fails)
BLOCK = 2.0           # s, held-out blocks of the significance test (shorter for short held-out data)
MIN_BLOCK = 0.5       # s, the shortest block (several PWM periods and sensor time constants)
BLOCKS_WANTED = 12    # blocks the held-out data are cut into at least, while blocks stay >= MIN_BLOCK


def assign(logs: list, holdout: list, fit_seconds: float) -> tuple[list, str]:
    """The roles of the logs -- [(log, "fit" | "hold" | "split")] -- and a sentence saying how they were split: held-out
    logs if given, else the last of several logs, else one log cut in two (fitting on at most fit_seconds s).
    """
    if holdout:
        return ([(lg, "fit") for lg in logs] + [(lg, "hold") for lg in holdout],
                f"{len(logs)} fitting log(s), {len(holdout)} held-out log(s)")
    if len(logs) >= 2:
        return ([(lg, "fit") for lg in logs[:-1]] + [(logs[-1], "hold")],
                f"{len(logs) - 1} fitting log(s); the last log ({logs[-1].name}) held out")
    return ([(logs[0], "split")],
            f"one log: fitted on the first part (up to {fit_seconds:.0f} s, at most half), scored on the rest")


def row_masks(lg: LogData, role: str, fit_seconds: float) -> tuple[np.ndarray, np.ndarray]:
    """Fitting and held-out row masks (N,) of one log in its role (a split log is cut at fit_seconds s or half its
    duration).
    """
    ok = (lg.time >= WARMUP) & ~jump_rows(lg)
    if role == "fit":
        return ok, np.zeros_like(ok)
    if role == "hold":
        return np.zeros_like(ok), ok
    cut = min(lg.duration / 2.0, fit_seconds)
    return ok & (lg.time < cut), ok & (lg.time >= cut)


def block_length(held_seconds: float) -> float:
    """Block length (s) of the significance test for held_seconds (s) of held-out data."""
    return float(np.clip(held_seconds / BLOCKS_WANTED, MIN_BLOCK, BLOCK))


def jump_rows(lg: LogData) -> np.ndarray:
    """Rows within JUMP_WINDOW (s) after a duty jump to or from 0 or 1: the log cannot say within a frame when the valve
    switched; later rows carry that as the frame-timing variance, these first ones are too non-linear.
    """
    d = lg.duty
    jump = np.zeros(len(d), dtype=bool)
    jump[1:] = np.any((np.abs(np.diff(d, axis=0)) > 0.3) & ((d[1:] <= 0) | (d[1:] >= 1) | (d[:-1] <= 0) |
                                                             (d[:-1] >= 1)), axis=1)
    n = max(1, int(JUMP_WINDOW * lg.rate))
    hits = np.convolve(jump.astype(float), np.ones(n), mode="full")[:len(d)]
    return hits > 0


def rest_rows(lg: LogData) -> np.ndarray:
    """Rows where a channel has been vented for at least 0.5 s and reads near zero (below 3 kPa: nothing but noise)."""
    n = max(1, int(0.5 * lg.rate))
    off = (lg.duty <= 0.0).astype(float)
    run = uniform_filter1d(off, n, axis=0, origin=(n - 1) // 2, mode="nearest") >= 1.0 - 1e-9
    return run & (np.abs(np.nan_to_num(lg.pressure, nan=1e9)) < 3000.0)


def valid_rows(lg: LogData, period_ticks: int, rate: float) -> dict:
    """Rows whose signal and its whole PWM-period average (m rows centred; period_ticks 1 ms ticks at row rate `rate`
    Hz) exist, per signal: (N, n) or (N, 1).
    """
    m = max(1, int(round(rate * period_ticks * TICK)))
    out = {}
    for s, x in (("pressure", lg.pressure), ("angle", lg.angle), ("supply", lg.supply)):
        if x is None:
            continue
        fin = np.isfinite(x if x.ndim == 2 else x[:, None])
        out[s] = uniform_filter1d(fin.astype(float), m, axis=0, mode="nearest") > 1.0 - 1e-9
    return out


