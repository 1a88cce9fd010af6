"""The firmware's own rules on the host: firmware/src/core compiled as a shared library (rules.cpp adds a buffer
platform and a C interface), so the diagnosis replay and its synthetic truth run the board's settings defaults,
valve soft-PWM driver and sensor path (transfer, calibration, filter) instead of copies.

    rules = Rules.for_settings({"pwm_hz": 25.0, "filter_tau": 0.1}, channels=2)
    open_ = rules.coils(duty_ticks, phase)          # (n_ticks, n) bool, the valve state per 1 ms tick
"""
from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from ..cbuild import build_shared
from ..errors import SoftgripError
from ..protocol import CHANNEL_ALL, SETTINGS

DUTY_FULL = 10000      # the firmware's duty units (valve_pwm.h)
TICK = 1e-3            # s, the firmware tick
_SHIM = Path(__file__).with_name("rules.cpp")
_LIB = None


def _firmware_src() -> Path:
    return Path(__file__).resolve().parents[3] / "firmware" / "src"


def load():
    """The compiled library (ctypes.CDLL); raises SoftgripError without a C++ compiler or the firmware sources."""
    global _LIB
    if _LIB is not None:
        return _LIB
    src = _firmware_src()
    core = src / "core"
    if not core.is_dir():
        raise SoftgripError(f"the firmware rules need the firmware sources ({core} is missing)")
    sources = [_SHIM] + sorted(core.glob("*.cpp"))
    headers = tuple(sorted(core.glob("*.h")) + sorted((src / "generated").glob("*.h")))
    try:
        out = build_shared("softgrip_firmware_rules", sources, headers, (core, src, src / "generated"),
                           defines=("SG_CHANNELS=4",))
    except RuntimeError as exc:
        raise SoftgripError(f"the firmware rules do not build: {exc}") from None
    if out is None:
        raise SoftgripError("the firmware rules need a C++ compiler (c++ or g++)")
    lib = ctypes.CDLL(str(out))
    u16 = np.ctypeslib.ndpointer(dtype=np.uint16, flags="C_CONTIGUOUS")
    i32 = np.ctypeslib.ndpointer(dtype=np.int32, flags="C_CONTIGUOUS")
    u8 = np.ctypeslib.ndpointer(dtype=np.uint8, flags="C_CONTIGUOUS")
    lib.fr_channels.restype = ctypes.c_int
    lib.fr_set.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_float]
    lib.fr_set.restype = ctypes.c_int
    lib.fr_get.argtypes = [ctypes.c_int, ctypes.c_int]
    lib.fr_get.restype = ctypes.c_float
    lib.fr_timing.argtypes = [i32]
    lib.fr_coils.argtypes = [ctypes.c_int, ctypes.c_int, u16, i32, u8]
    lib.fr_sensors.argtypes = [ctypes.c_int, u16, i32]
    lib.fr_filter_alpha_q8.restype = ctypes.c_int
    lib.fr_pa_table.argtypes = [ctypes.c_int, i32]
    _LIB = lib
    return lib


def duty_units(duty) -> np.ndarray:
    """Duty fractions 0..1 in the firmware's units (0..DUTY_FULL), rounded as the host sends them."""
    return np.clip(np.floor(np.asarray(duty, dtype=float) * DUTY_FULL + 0.5), 0, DUTY_FULL).astype(np.uint16)


class Rules:
    """The core configured with one rig's settings. `settings` maps schema names to a value or a list per channel
    (channel 1 first); the rest keep the firmware's defaults. Per-channel values are kept per group of the
    core's channels (a log with more channels than the core is replayed in groups)."""

    def __init__(self, settings: dict | None = None, channels: int = 1):
        self.lib = load()
        self.core_channels = int(self.lib.fr_channels())
        self.channels = int(channels)
        self.settings = dict(settings or {})
        self._group(0)
        t = np.zeros(4, dtype=np.int32)
        self.lib.fr_timing(t)
        self.period, self.min_pulse, self.hit, self.hold_q = (int(x) for x in t)
        self.alpha_q8 = int(self.lib.fr_filter_alpha_q8())
        self._tables: dict = {}

    @classmethod
    def for_settings(cls, settings: dict | None, channels: int = 1) -> "Rules":
        """The core configured with `settings` (schema names to SI values or per-channel lists) for `channels` channels.
        """
        return cls(settings, channels)

    # Loads the defaults, then this rig's settings for channels first .. first + core_channels - 1, and configures.
    def _group(self, first: int) -> None:
        lib = self.lib
        lib.fr_defaults()
        for name, v in self.settings.items():
            spec = SETTINGS.get(name)
            if spec is None:
                continue
            vals = list(v) if isinstance(v, (list, tuple, np.ndarray)) else None
            for c in range(self.core_channels if spec.per_channel else 1):
                x = v if vals is None else (vals[min(first + c, len(vals) - 1)] if vals else spec.default)
                st = lib.fr_set(spec.id, c if spec.per_channel else CHANNEL_ALL, float(x))
                if st != 0:
                    raise SoftgripError(f"setting {name} = {x!r} is refused by the firmware (status {st}; range "
                                        f"{spec.min:g}..{spec.max:g})")
        lib.fr_configure()

    def get(self, name: str, ch: int = 0) -> float:
        """Value of a setting (SI unit) as the firmware holds it for channel ch (0-based)."""
        self._group(ch - ch % self.core_channels)
        return float(self.lib.fr_get(SETTINGS[name].id, ch % self.core_channels))

    def coils(self, duty_ticks: np.ndarray, phase) -> np.ndarray:
        """Valve state per tick, (n_ticks, n) bool, from the per-tick duty (n_ticks, n) 0..1 and each channel's phase
        (ticks from tick 0 to its next period start, counted back: tick k starts a period where (k + phase) % period
        == 0) -- the firmware's driver: on-time latched at each period start, min pulse, duty 0 and 1 at once.
        """
        d = np.ascontiguousarray(duty_units(duty_ticks).reshape(len(duty_ticks), -1))
        n = d.shape[1]
        ph = np.ascontiguousarray(np.broadcast_to(np.asarray(phase, dtype=np.int32), (n,)))
        out = np.zeros(d.shape, dtype=np.uint8)
        self.lib.fr_coils(d.shape[0], n, d, ph, out)
        return out.astype(bool)

    def sensors(self, raw: np.ndarray, supply_raw: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
        """Pressures (Pa gauge) the firmware reports per tick for raw 10-bit readings (n_ticks, n) of the channels and
        optionally (n_ticks,) of the supply sensor: filter, transfer and calibration as on the board.
        """
        raw = np.asarray(raw).reshape(len(raw), -1)
        n_ticks, n = raw.shape
        out = np.zeros((n_ticks, n))
        sup = None
        g = self.core_channels
        for first in range(0, n, g):
            self._group(first)
            buf = np.zeros((n_ticks, 5), dtype=np.uint16)
            cols = min(g, n - first, 4)
            buf[:, :cols] = np.clip(raw[:, first:first + cols], 0, 1023)
            if supply_raw is not None:
                buf[:, 4] = np.clip(supply_raw, 0, 1023)
            res = np.zeros((n_ticks, 5), dtype=np.int32)
            self.lib.fr_sensors(n_ticks, np.ascontiguousarray(buf), res)
            out[:, first:first + cols] = res[:, :cols] / 256.0
            if first == 0 and supply_raw is not None:
                sup = res[:, 4] / 256.0
        self._group(0)
        return out, sup

    def pressure_of_count(self, counts: np.ndarray, ch: int | None) -> np.ndarray:
        """Pressure (Pa gauge) the firmware's transfer and calibration give for Q6 counts (float; linear between the
        core's values at whole counts) on channel ch (0-based) or, with ch None, the supply sensor.
        """
        key = "supply" if ch is None else ch
        if key not in self._tables:
            first = 0 if ch is None else ch - ch % self.core_channels
            self._group(first)
            tab = np.zeros(65536, dtype=np.int32)
            self.lib.fr_pa_table(self.core_channels if ch is None else ch - first, tab)
            self._group(0)
            tab = tab / 256.0
            self._tables[key] = (tab, tab[1:].copy())
        tab, above = self._tables[key]
        c = np.clip(counts, 0.0, 65535.0)
        i = np.minimum(c.astype(np.intp), 65534)   # the floor: c >= 0
        f = c - i
        lo, hi = tab.take(i), above.take(i)    # the core's values at counts i and i + 1
        lo *= 1.0 - f
        hi *= f
        lo += hi
        return lo

    def reading(self, raw: np.ndarray, first: int = 0, ch: int | None = 0) -> np.ndarray:
        """The sensor path vectorised: pressures (Pa gauge) per tick from continuous readings (n_ticks, n) in ADC counts
        (the mean of the dithered 10-bit reading, 0..1023) on channels first.., or with ch None the supply sensor:
        the core's first-order filter in Q6 counts with its coefficient (alpha_q8 / 256, primed by the first
        reading), then its transfer and calibration. Equal to `sensors` on whole readings up to the core's truncation
        of the filter state to whole Q6 counts (tests/diagnosis/test_firmware_rules.py).
        """
        from scipy.signal import lfilter
        x = 64.0 * np.clip(np.asarray(raw, dtype=float), 0.0, 1023.0)
        x2 = x.reshape(len(x), -1)
        a = self.alpha_q8 / 256.0 if self.alpha_q8 < 256 else 1.0
        y = lfilter([a], [1.0, -(1.0 - a)], x2 - x2[:1], axis=0) + x2[:1]
        out = np.empty_like(y)
        for c in range(y.shape[1]):
            out[:, c] = self.pressure_of_count(y[:, c], None if ch is None else first + c)
        return out.reshape(x.shape)
