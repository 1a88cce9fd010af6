"""The valve and pump commands per 1 ms firmware tick, rebuilt from the duty and pump columns of a log."""
from __future__ import annotations

import numpy as np

from ..firmware_rules import TICK


def duty_at_ticks(time: np.ndarray, duty: np.ndarray, n_ticks: int, shift: float = 0.0,
                  continuous: np.ndarray | None = None, bracket: int = 0) -> np.ndarray:
    """Duty (0..1) per 1 ms tick from log rows at `time` (s). A row reports the duty in force at its frame. A held duty
    (DUTY mode, bang-bang) changed somewhere since the previous frame, so each change is placed half a row interval
    before the row that first shows it. Where `continuous` (N, n) marks rows whose duty the firmware recomputes every
    tick (PID, trajectories, potentiometer), the duty between rows is interpolated instead: a row's value is that of
    its own tick, and a period start between two rows latches something in between; bracket -1 or +1 takes the lower
    or the higher of the two rows instead (the ends of what the log allows). `shift` (s) moves every change later
    (the frame-timing sensitivity).
    """
    half = 0.5 * float(np.median(np.diff(time))) if len(time) > 1 else 0.0
    idx = np.searchsorted(time, np.arange(n_ticks) * TICK + half - shift + 1e-9, side="right") - 1
    out = duty[np.clip(idx, 0, len(time) - 1)]
    if continuous is None or not continuous.any():
        return out
    at = np.arange(n_ticks) * TICK - shift
    near = np.clip(np.searchsorted(time, at - half, side="left"), 0, len(time) - 1)
    before = np.clip(np.searchsorted(time, at, side="right") - 1, 0, len(time) - 1)
    after = np.clip(before + 1, 0, len(time) - 1)
    out = out.copy()
    for c in range(duty.shape[1]):
        mask = continuous[near, c]
        if not mask.any():
            continue
        if bracket == 0:
            out[mask, c] = np.interp(at[mask], time, duty[:, c])
        else:
            pick = np.minimum if bracket < 0 else np.maximum
            out[mask, c] = pick(duty[before[mask], c], duty[after[mask], c])
    return out
