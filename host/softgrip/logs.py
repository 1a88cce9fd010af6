"""The softgrip log: CSV with one row per telemetry frame plus a JSON sidecar (docs/log-format.md).

The format is stable because people bring logs from their own rigs to `softgrip diagnose`.
"""
from __future__ import annotations

import csv
import io
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import SoftgripError

FORMAT = "softgrip-log"
FORMAT_VERSION = 2
READ_VERSIONS = (1, 2)            # versions read_log understands (version 1 has no exhaust column nor duty_logged)
DUTY_LOGGED = ("commanded", "latched")
CLOCK_WRAP_S = 2 ** 32 * 1e-6     # the firmware's u32 microsecond clock wraps after 71.6 min
PER_CHANNEL = ("pressure_Pa", "setpoint_Pa", "duty", "mode", "faults")
GLOBAL_TAIL = ("faults", "flags", "pump", "supply_Pa")


def columns(channels: int, angles: bool = False, exhaust: bool = False) -> list[str]:
    """Column names of a log with n channels (exhaust-duty columns on rigs with 2/2 exhaust valves, angle columns when
    bending angles are recorded).
    """
    cols = ["time_s", "counter"]
    for i in range(1, channels + 1):
        cols += [f"ch{i}_{c}" for c in PER_CHANNEL]
    cols += list(GLOBAL_TAIL)
    if exhaust:
        cols += [f"ch{i}_exhaust_duty" for i in range(1, channels + 1)]
    if angles:
        cols += [f"ch{i}_angle_deg" for i in range(1, channels + 1)]
    cols.append("gap")
    return cols


def sidecar_path(path: str | os.PathLike) -> Path:
    """The path of a log's JSON sidecar (the log's name plus .json)."""
    p = Path(path)
    return p.with_suffix(p.suffix + ".json") if p.suffix != ".json" else p


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.9g}"
    return str(v)


class LogWriter:
    """Writes telemetry rows as they arrive; every write is flushed so a crash or Ctrl-C keeps all rows.

    exhaust=True writes the ch{i}_exhaust_duty columns (a rig with 2/2 exhaust valves) from each frame's
    `exhaust_duty`; duty_logged says what the duty columns hold ("commanded" or "latched")."""

    def __init__(self, path: str | os.PathLike, channels: int, meta: dict | None = None, angles: bool = False,
                 exhaust: bool = False, duty_logged: str = "commanded"):
        if duty_logged not in DUTY_LOGGED:
            raise SoftgripError(f"duty_logged must be one of {', '.join(DUTY_LOGGED)}, got {duty_logged!r}")
        self.path = Path(path)
        self.channels = channels
        self.angles = angles
        self.exhaust = exhaust
        self.meta = {"format": FORMAT, "format_version": FORMAT_VERSION, "channels": channels,
                     "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "duty_logged": duty_logged, **(meta or {})}
        self.rows = 0
        self.gaps = 0
        self._last_counter: int | None = None
        self._last_time: float | None = None
        self._time_offset = 0.0
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._f = open(self.path, "w", newline="", buffering=1 << 16)
        except OSError as exc:
            raise SoftgripError(f"cannot write {self.path}: {exc.strerror}") from None
        self._f.write(",".join(columns(channels, angles, exhaust)) + "\n")
        self._f.flush()
        self.write_sidecar()

    def write(self, frames, angles_deg=None) -> None:
        """Appends telemetry frames (softgrip.protocol.Telemetry) and flushes; angles_deg (degrees) per frame when
        recorded.
        """
        buf = io.StringIO()
        for k, t in enumerate(frames):
            gap = 0
            if self._last_counter is not None:
                gap = (t.counter - self._last_counter - 1) & 0xFFFF
            self._last_counter = t.counter
            self.gaps += gap
            row = t.row()
            if self._last_time is not None and row[0] < self._last_time - CLOCK_WRAP_S / 2:
                self._time_offset += CLOCK_WRAP_S         # unwrap: time_s keeps increasing in long logs
            self._last_time = row[0]
            row[0] += self._time_offset
            if self.exhaust:
                row += [float(x) for x in t.exhaust_duty]
            if self.angles:
                row += list(angles_deg[k]) if angles_deg is not None else [float("nan")] * self.channels
            row.append(gap)
            buf.write(",".join(map(_fmt, row)))
            buf.write("\n")
            self.rows += 1
        self._f.write(buf.getvalue())
        self._f.flush()

    def write_sidecar(self, **extra) -> None:
        """Writes the sidecar JSON (metadata, row and gap counts, plus extra) atomically."""
        self.meta.update(extra)
        self.meta.update(rows=self.rows, gaps=self.gaps)
        tmp = sidecar_path(self.path).with_suffix(".tmp")
        tmp.write_text(json.dumps(self.meta, indent=2, default=_json_default) + "\n")
        os.replace(tmp, sidecar_path(self.path))

    def close(self, **extra) -> None:
        """Flushes and closes the log, then writes the sidecar with the finishing time and extra."""
        if self._f.closed:
            return
        self._f.flush()
        os.fsync(self._f.fileno())
        self._f.close()
        self.write_sidecar(finished=time.strftime("%Y-%m-%dT%H:%M:%S%z"), **extra)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.integer, np.floating)):
        return o.item()
    return str(o)


@dataclass
class Log:
    """A log read back: arrays of shape (N,) or (N, channels), SI units; missing columns are NaN."""
    path: Path
    time: np.ndarray
    counter: np.ndarray
    pressure: np.ndarray
    setpoint: np.ndarray
    duty: np.ndarray
    mode: np.ndarray
    channel_faults: np.ndarray
    faults: np.ndarray
    flags: np.ndarray
    pump: np.ndarray
    supply: np.ndarray
    angle: np.ndarray | None
    gap: np.ndarray
    meta: dict = field(default_factory=dict)
    exhaust_duty: np.ndarray | None = None   # (N, channels) 0..1, the 2/2 exhaust valves' duty; None on 3/2 rigs

    @property
    def channels(self) -> int:
        """Number of channels in the log."""
        return self.pressure.shape[1]

    @property
    def format_version(self) -> int:
        """The sidecar's format_version (1 when it has none)."""
        return int(self.meta.get("format_version", 1))

    @property
    def duty_logged(self) -> str:
        """What the duty columns hold: "commanded" (the controller's duty at the row) or "latched" (the on-time fraction
        latched at the last PWM period start).
        """
        return self.meta.get("duty_logged", "commanded")

    def setting(self, name: str, channel: int = 1, default=None):
        """Value (SI unit) of setting `name` for 1-based channel `channel` from the sidecar's settings (a list is per
        channel, channel 1 first; a scalar holds for every channel); `default` when the sidecar does not have it.
        """
        return channel_setting(self.meta.get("settings") or {}, name, channel, default)

    @property
    def frames_lost(self) -> int:
        """Telemetry frames missing from the log (the sum of the gap column)."""
        return int(self.gap.sum())

    def __len__(self) -> int:
        return len(self.time)


def channel_setting(settings: dict, name: str, channel: int = 1, default=None):
    """Value of setting `name` for 1-based `channel` in a settings dict (list: per channel; scalar: all channels)."""
    v = settings.get(name, default)
    if isinstance(v, (list, tuple)):
        if not 1 <= channel <= len(v):
            raise SoftgripError(f"setting {name} has {len(v)} values; no value for channel {channel}")
        return v[channel - 1]
    return v


# Checks a sidecar's format version and duty_logged; raises SoftgripError with one line.
def _check_meta(side: Path, meta: dict) -> None:
    if meta.get("format", FORMAT) != FORMAT:
        return                                    # a user's own sidecar: kept, not checked
    version = meta.get("format_version", 1)
    if version not in READ_VERSIONS:
        raise SoftgripError(f"{side}: format_version {version!r} is not one this softgrip reads "
                            f"({', '.join(map(str, READ_VERSIONS))})")
    if meta.get("duty_logged", "commanded") not in DUTY_LOGGED:
        raise SoftgripError(f"{side}: duty_logged must be one of {', '.join(DUTY_LOGGED)}, "
                            f"got {meta['duty_logged']!r}")


def read_log(path: str | os.PathLike) -> Log:
    """Reads a softgrip log (or a user's CSV with at least time_s and ch1_pressure_Pa) into numpy arrays: time s,
    pressures Pa gauge, duty 0..1, angle rad.
    """
    path = Path(path)
    try:
        with open(path, newline="") as f:
            header = next(csv.reader(f), None)
    except OSError as exc:
        raise SoftgripError(f"cannot read {path}: {exc.strerror}") from None
    if not header:
        raise SoftgripError(f"{path} is empty")
    header = [h.strip() for h in header]
    if "time_s" not in header or "ch1_pressure_Pa" not in header:
        raise SoftgripError(f"{path} is not a softgrip log: it needs the columns time_s and ch1_pressure_Pa "
                            "(see docs/log-format.md)")
    try:
        data = np.genfromtxt(path, delimiter=",", skip_header=1, dtype=float, invalid_raise=True, ndmin=2)
    except ValueError as exc:
        raise SoftgripError(f"{path}: malformed row ({str(exc).splitlines()[0]})") from None
    if data.size == 0:
        data = np.zeros((0, len(header)))
    if data.shape[1] != len(header):
        raise SoftgripError(f"{path}: rows have {data.shape[1]} values but the header names {len(header)}")
    idx = {h: i for i, h in enumerate(header)}
    n = 0
    while f"ch{n + 1}_pressure_Pa" in idx:
        n += 1
    nan = np.full(len(data), np.nan)

    def col(name, default=nan):
        return data[:, idx[name]] if name in idx else default

    def per(suffix, default=np.nan):
        return np.stack([col(f"ch{i}_{suffix}", np.full(len(data), default)) for i in range(1, n + 1)], axis=1)

    angle = per("angle_deg") if "ch1_angle_deg" in idx else None
    exhaust = per("exhaust_duty") if any(f"ch{i}_exhaust_duty" in idx for i in range(1, n + 1)) else None
    meta = {}
    side = sidecar_path(path)
    if side.exists():
        try:
            meta = json.loads(side.read_text())
        except json.JSONDecodeError as exc:
            raise SoftgripError(f"{side}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
        if not isinstance(meta, dict):
            raise SoftgripError(f"{side}: the sidecar must be a JSON object")
        _check_meta(side, meta)
    return Log(path=path, time=col("time_s"), counter=col("counter"), pressure=per("pressure_Pa"),
               setpoint=per("setpoint_Pa"), duty=per("duty"), mode=per("mode", 0), channel_faults=per("faults", 0),
               faults=col("faults", np.zeros(len(data))), flags=col("flags", np.zeros(len(data))),
               pump=col("pump"), supply=col("supply_Pa"),
               angle=np.deg2rad(angle) if angle is not None else None, gap=col("gap", np.zeros(len(data))),
               meta=meta, exhaust_duty=exhaust)
