"""Replays a log's inputs through softgrip.plant and returns what the log would have measured.

The valve commands are rebuilt at the firmware's 1 kHz tick from the logged duty (commands.py) and driven through
the firmware's own soft-PWM driver (softgrip.firmware_rules: on-time latched at each period start, minimum pulse,
duty 0 and 1 at once), the supply valve and, on 2/2 rigs, the exhaust valve. The measurement is the plant's lagged
sensor voltage through the firmware's sensor path (filter, transfer, calibration; softgrip.firmware_rules). The
10-bit conversion is the datasheet's ideal transfer, round(V 1024 / Vref) (first step at 0.5 LSB; what both
emulator backends deliver), so a dithered reading carries no mean bias and the replay feeds the filter the
continuous reading; a real ADC's offset error (+-2 LSB) is a sensor offset to the diagnosis.
Output candidates then act on these signals."""
from __future__ import annotations

import copy

import numpy as np

from ..firmware_rules import TICK, Rules
from ..plant import Override, Plant, PlantConfig
from ..plant import layout as L
from .commands import duty_at_ticks
from .logdata import LogData


class Simulator:
    """Replays one log (or its first ticks) for a plant config and parameter overrides."""

    def __init__(self, log: LogData, config: PlantConfig, substep: float | None = None):
        self.substep = substep or config.max_substep
        self.log = log
        self.config = copy.deepcopy(config)
        self.config.channels = log.channels
        self.config.sensor.noise = 0.0
        if substep:
            self.config.max_substep = substep
        self.rules = Rules(log.settings, log.channels)
        self.period, self.min_pulse = self.rules.period, self.rules.min_pulse
        self.n_ticks = int(np.floor(log.time[-1] / TICK)) + 2
        self.shift = 0
        self.supply0 = 0.0             # Pa gauge in the supply when the log starts (set by the dataset)
        self.interpolate = False       # rebuild recomputed (PID) duties by interpolation instead of holding
        self.bracket = 0               # -1 / +1: rebuild them from the lower / higher neighbouring row instead
        self.phase = np.zeros(log.channels, dtype=int)
        self._coil_cache: dict = {}
        self.sample_tick = np.clip(np.round(log.time / TICK).astype(int), 0, self.n_ticks - 1)
        self.plant = Plant(self.config)
        self._coils = None
        self.set_shift(0, force=True)

    def coils(self):
        """Valve states (n_ticks, n) for the current phases: supply valves, and exhaust valves or None (3/2 rigs)."""
        if self._coils is None:
            cols, ex = [], []
            for c in range(self.log.channels):
                key = (c, int(self.phase[c]), self.shift, self.interpolate, self.bracket)
                if key not in self._coil_cache:
                    if len(self._coil_cache) > 32 * self.log.channels:
                        self._coil_cache.clear()
                    sup = self.rules.coils(self.duty_ticks[:, c:c + 1], self.phase[c])[:, 0]
                    exh = None if self.exhaust_ticks is None else \
                        self.rules.coils(self.exhaust_ticks[:, c:c + 1], self.phase[c])[:, 0]
                    self._coil_cache[key] = (sup, exh)
                sup, exh = self._coil_cache[key]
                cols.append(sup)
                ex.append(exh)
            self._coils = (np.stack(cols, axis=1), None if self.exhaust_ticks is None else np.stack(ex, axis=1))
        return self._coils

    def set_phase(self, phase) -> None:
        """Sets the soft-PWM phase per channel (ticks, taken modulo the PWM period)."""
        phase = np.asarray(phase, dtype=int) % self.period
        if self._coils is not None and np.array_equal(phase, self.phase):
            return
        self.phase = phase
        self._coils = None

    def set_shift(self, ticks: int, interpolate: bool = False, bracket: int = 0, force: bool = False) -> None:
        """Moves every logged command change by `ticks` 1 ms ticks (the frame-timing sensitivity of the replay); with
        interpolate, the duty of rows the firmware recomputes every tick is interpolated between rows; with bracket
        -1 / +1 it is the lower / higher of the two rows around the tick (commands.duty_at_ticks).
        """
        if not force and ticks == self.shift and interpolate == self.interpolate and bracket == self.bracket:
            return
        self.shift, self.interpolate, self.bracket = int(ticks), bool(interpolate), int(bracket)
        off = self.shift * TICK
        lg = self.log
        self.duty_ticks = duty_at_ticks(lg.time, lg.duty, self.n_ticks, off,
                                        lg.continuous if interpolate or bracket else None, self.bracket)
        self.exhaust_ticks = None if lg.exhaust is None else duty_at_ticks(lg.time, lg.exhaust, self.n_ticks, off)
        self.pump_ticks = duty_at_ticks(lg.time, lg.pump[:, None], self.n_ticks, off)[:, 0]
        self._coils = None

    def run(self, global_edits: dict | None = None, channel_edits: dict | None = None,
            n_ticks: int | None = None, substep: float | None = None) -> dict:
        """Replays ticks [0, n_ticks) with global config edits {path: value} and per-channel overrides {path: [value per
        channel]} (SI units), at plant sub-step substep (s); returns tick-rate arrays: reading (Pa gauge), angle
        (rad), supply (Pa gauge).
        """
        n_ticks = self.n_ticks if n_ticks is None else min(n_ticks, self.n_ticks)
        cfg_new = copy.deepcopy(self.config)
        cfg_new.max_substep = substep or self.substep
        for path, v in (global_edits or {}).items():
            _set(cfg_new, path, v)
        effects = []
        for path, vals in (channel_edits or {}).items():
            for c, v in enumerate(vals):
                effects.append(Override(path, float(v), channels=(c + 1,)))
        self.plant.config = cfg_new
        self.plant.effects = effects
        self.plant.rebuild()
        self.plant.reset()
        if self.supply0 > 0:        # the supply need not be empty when a log starts (a fitted nuisance)
            gp = self.plant.GP
            self.plant.GS[L.GS_MS] *= ((self.supply0 + gp[L.G_PATM]) / gp[L.G_PATM]) ** (1.0 / gp[L.G_K])
        t = np.arange(n_ticks) * TICK
        sup, exh = self.coils()
        out = self.plant.replay(t, sup[:n_ticks], self.pump_ticks[:n_ticks],
                                exhaust=None if exh is None else exh[:n_ticks])
        # the reading of tick k is the sensor at the start of the tick = the end of tick k-1
        raw = 1024.0 * out["sensor_volts"] / out["vcc"][:, None]
        raw = np.vstack([raw[:1] * 0.0 + 1024.0 * cfg_new.sensor.offset, raw[:-1]])
        reading = self.rules.reading(raw)
        sc = cfg_new.sensor
        ps = np.concatenate([[0.0], out["supply_pressure"][:-1]])
        supply = self.rules.reading(1024.0 * (sc.offset + sc.gain * ps), ch=None)
        return {"reading": reading, "angle": out["angle"], "supply": supply, "n_ticks": n_ticks}


# Sets a dotted config path, scaling when the value is given as ("scale", factor).
def _set(cfg, path: str, value) -> None:
    from ..plant.effects import set_path
    set_path(cfg, path, value)
