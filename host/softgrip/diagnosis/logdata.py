"""Logs as the diagnosis sees them: recorded inputs (valve duty, pump), measured signals, firmware settings."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SoftgripError
from ..logs import Log, read_log
from ..protocol import SETTINGS

CONTINUOUS_MODES = (3, 4, 5)   # PID, TRAJECTORY, POT_DUTY: the duty is recomputed every tick (protocol modes)


@dataclass
class LogData:
    """One log: time (N,) from 0, duty (N, n) 0..1, pump (N,) 0/1, pressure (N, n) Pa, angle (N, n) rad or None,
    supply (N,) Pa or None, settings {name: value, or a list per channel} as the sidecar gives them (what it does
    not give is the firmware's default, `setting`); continuous (N, n) true where the channel's duty is
    recomputed every tick (closed loop, potentiometer) rather than held; exhaust (N, n) the 2/2 exhaust valve's
    commanded duty or None (3/2 rigs)."""
    name: str
    time: np.ndarray
    duty: np.ndarray
    pump: np.ndarray
    pressure: np.ndarray
    angle: np.ndarray | None
    supply: np.ndarray | None
    settings: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    continuous: np.ndarray | None = None
    exhaust: np.ndarray | None = None

    def setting(self, name: str, ch: int = 0) -> float:
        """Value (SI unit) of a firmware setting for channel ch (0-based; per-channel settings are lists in the
        sidecar), the firmware's default (the schema's table) when the sidecar does not give it.
        """
        v = self.settings.get(name, SETTINGS[name].default)
        if isinstance(v, (list, tuple)):
            v = v[min(ch, len(v) - 1)] if v else SETTINGS[name].default
        return float(v)

    @property
    def channels(self) -> int:
        """Number of channels in the log."""
        return self.pressure.shape[1]

    @property
    def rate(self) -> float:
        """Row rate, Hz (1 / the median row interval)."""
        return 1.0 / float(np.median(np.diff(self.time))) if len(self.time) > 1 else 1.0

    @property
    def duration(self) -> float:
        """Time from the first row to the last, s."""
        return float(self.time[-1] - self.time[0]) if len(self.time) else 0.0

    def active(self) -> np.ndarray:
        """Per-channel true when the channel's valve was ever commanded (an idle channel says nothing)."""
        return np.nanmax(self.duty, axis=0) > 0.0

    def slice(self, i0: int, i1: int) -> "LogData":
        """The sub-log of rows with i0 <= index < i1 (times kept as they are)."""
        cut = lambda a: None if a is None else a[i0:i1]
        return LogData(self.name, self.time[i0:i1], self.duty[i0:i1], self.pump[i0:i1], self.pressure[i0:i1],
                       cut(self.angle), cut(self.supply), dict(self.settings), list(self.notes),
                       cut(self.continuous), cut(self.exhaust))


# The sidecar's firmware settings the schema knows, as numbers (a list per channel where the sidecar gives one);
# raises SoftgripError on a value that is not a number. Unknown keys are left out.
def _settings(meta: dict) -> dict:
    raw = meta.get("settings") or {}
    if not isinstance(raw, dict):
        raise SoftgripError("the sidecar's settings are not a table of name: value")
    out = {}
    for name, v in raw.items():
        if name not in SETTINGS:
            continue
        try:
            out[name] = [float(x) for x in v] if isinstance(v, (list, tuple)) else float(v)
        except (TypeError, ValueError):
            raise SoftgripError(f"sidecar setting {name} is not a number: {v!r}") from None
    return out


def from_log(log: Log) -> LogData:
    """Converts a softgrip.logs.Log into LogData (SI units, time from 0); raises SoftgripError when it cannot be
    replayed.
    """
    name = Path(log.path).name
    if len(log) < 20:
        raise SoftgripError(f"{name}: only {len(log)} rows; the diagnosis needs at least 20")
    t = np.asarray(log.time, dtype=float)
    notes = []
    if np.any(np.isnan(t)):
        raise SoftgripError(f"{name}: time_s has missing values")
    dt = np.diff(t)
    if np.any(dt < 0):                                     # the board's microsecond clock wrapped (71.6 min)
        wraps = np.cumsum(np.concatenate([[0], dt < -1000.0]))
        t = t + wraps * 4294.967296
        if np.any(np.diff(t) <= 0):
            raise SoftgripError(f"{name}: time_s goes backwards")
        notes.append("time wrapped and was unwrapped")
    duty = np.asarray(log.duty, dtype=float)
    if np.all(np.isnan(duty)):
        raise SoftgripError(f"{name}: no ch{{i}}_duty columns; the diagnosis replays the valve commands "
                            "(see docs/log-format.md)")
    duty = _fill(duty)
    pump = np.asarray(log.pump, dtype=float)
    if np.all(np.isnan(pump)):
        pump = np.ones(len(t))
        notes.append("no pump column: pump assumed running")
    pump = (_fill(pump[:, None])[:, 0] > 0.5).astype(float)
    pressure = np.asarray(log.pressure, dtype=float)
    angle = None if log.angle is None or np.all(np.isnan(log.angle)) else np.asarray(log.angle, dtype=float)
    settings = _settings(log.meta)
    supply = None
    flags = np.nan_to_num(np.asarray(log.flags, dtype=float)).astype(np.int64)
    ps = np.asarray(log.supply, dtype=float)
    fitted = np.any(flags & 4) or float(np.atleast_1d(settings.get("supply_fitted", 0.0))[0]) >= 0.5
    # a supply column counts where the flags or settings say a sensor is fitted, or where it plainly moves
    if np.isfinite(ps).sum() >= 20 and (fitted or float(np.nanstd(ps)) > 1e3):
        supply = ps
    if log.frames_lost:
        notes.append(f"{log.frames_lost} telemetry frames lost (inputs held over the gaps)")
    mode = np.nan_to_num(np.asarray(log.mode, dtype=float), nan=1.0)
    continuous = np.isin(mode.astype(np.int64), CONTINUOUS_MODES)
    if str(log.meta.get("duty_logged", "commanded")) == "latched":
        continuous[:] = False      # the on-time latched at each period start: a held value, not a sample
        notes.append("duty_logged latched: the duty is the on-time fraction latched at each period start")
    exhaust = getattr(log, "exhaust_duty", None)
    if exhaust is not None:
        exhaust = np.asarray(exhaust, dtype=float)
        exhaust = None if np.all(np.isnan(exhaust)) else np.clip(_fill(exhaust), 0.0, 1.0)
    if np.all(np.isnan(pressure)):
        raise SoftgripError(f"{name}: every pressure value is blank")
    return LogData(name, t - t[0], np.clip(duty, 0.0, 1.0), pump, pressure, angle, supply, settings, notes,
                   continuous, exhaust)


# Fills NaNs by holding the previous value (zero before the first).
def _fill(a: np.ndarray) -> np.ndarray:
    a = a.copy()
    for c in range(a.shape[1]):
        col = a[:, c]
        bad = np.isnan(col)
        if bad.any():
            idx = np.where(~bad, np.arange(len(col)), 0)
            np.maximum.accumulate(idx, out=idx)
            col[:] = np.where(np.isnan(col[idx]), 0.0, col[idx])
    return a


def load(path) -> LogData:
    """Reads one log file into LogData."""
    return from_log(read_log(path))
