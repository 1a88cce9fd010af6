"""Rebuilds the supply-valve coil sequence at the firmware's 1 kHz tick from the logged duty.

The firmware (firmware/src/core/valve_pwm.cpp) computes each period's on-ticks from the duty at the
period start (rounded so no pulse is shorter than min_pulse), switches at once for duty 0 and 1, and
never switches twice within min_pulse. The log does not say where the periods start, so the phase
(ticks from the log's first row to a period start) is an input here; the diagnosis fits it."""
from __future__ import annotations

import numpy as np

TICK = 1e-3


# On-ticks for duty fractions within a period as the tick computes them (firmware valve::on_ticks_fast: duty x
# round(period 65536 / 10000), rounded >> 16, at most the period; this differs from the plain division by a tick
# in thin duty bands, which matters where a rounding step to the whole period lies), vectorised.
def on_ticks_for(duty, period: int, min_pulse: int) -> np.ndarray:
    d = np.clip(np.floor(np.asarray(duty) * 10000.0 + 0.5), 0, 10000).astype(np.int64)
    scale = int(np.float32(period) * np.float32(65536.0 / 10000.0) + np.float32(0.5))
    on = np.minimum((d * scale + 0x8000) >> 16, period)
    short_on = (on > 0) & (on < min_pulse)
    on = np.where(short_on, np.where(on * 2 >= min_pulse, min_pulse, 0), on)
    off = period - on
    short_off = (off > 0) & (off < min_pulse)
    return np.where(short_off, np.where(off * 2 >= min_pulse, period - min_pulse, period), on)


# Duty per tick. A row reports the duty in force at its frame. A held duty (DUTY mode, bang-bang) changed
# somewhere since the previous frame, so each change is placed half a row interval before the row that first
# shows it. Where `continuous` (N, n) marks rows whose duty the firmware recomputes every tick (PID,
# trajectories, potentiometer), the duty between rows is interpolated instead: a row's value is that of its
# own tick, and a period start between two rows latches something in between; bracket -1 or +1 takes the
# lower or the higher of the two rows instead (the ends of what the log allows).
# `shift` (s) moves every change later (the frame-timing sensitivity).
def duty_at_ticks(time: np.ndarray, duty: np.ndarray, n_ticks: int, shift: float = 0.0,
                  continuous: np.ndarray | None = None, bracket: int = 0) -> np.ndarray:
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


# Firmware timing (period and min pulse in ticks) from the log's settings.
def timing(settings: dict) -> tuple[int, int]:
    period = max(2, int(1000.0 / float(settings.get("pwm_hz", 20.0)) + 0.5))
    mp = min(int(float(settings.get("min_pulse", 0.004)) * 1000.0 + 0.5), period // 2)
    return period, mp


# Coil drive (n_ticks,) bool for one channel from its per-tick duty, with the period starting at `phase`.
def coil_sequence(duty_ticks: np.ndarray, period: int, min_pulse: int, phase: int) -> np.ndarray:
    n = len(duty_ticks)
    pos = (np.arange(n) + int(phase)) % period
    starts = np.flatnonzero(pos == 0)
    if len(starts) == 0 or starts[0] != 0:
        starts = np.concatenate([[0], starts])
    d0 = duty_ticks[starts]
    on = on_ticks_for(d0, period, min_pulse)
    if starts[0] == 0 and pos[0] != 0:                 # the period running at the first row started before it
        on[0] = on_ticks_for(duty_ticks[:1], period, min_pulse)[0]
    on_t = np.repeat(on, np.diff(np.concatenate([starts, [n]])))
    d = np.floor(duty_ticks * 10000.0 + 0.5)
    want = np.where(d <= 0, False, np.where(d >= 10000, True, pos < on_t))
    return _min_pulse(want, min_pulse)


# Applies the driver's rule that the coil never switches within min_pulse ticks of its last switch.
def _min_pulse(want: np.ndarray, mp: int) -> np.ndarray:
    if mp <= 1 or len(want) == 0:
        return want.copy()
    edges = np.flatnonzero(np.diff(want.astype(np.int8))) + 1
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [len(want)]])
    out = np.zeros(len(want), dtype=bool)
    state, last = False, -10 ** 9
    for s, e, w in zip(starts.tolist(), ends.tolist(), want[starts].tolist()):
        if w != state:
            at = max(s, last + mp)
            if at < e:
                out[s:at] = state
                state, last = w, at
        out[max(s, last) if last >= s else s:e] = state
    return out
