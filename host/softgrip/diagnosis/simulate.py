"""Replays a log's inputs through softgrip.plant and returns what the log would have measured.

Measurement model (firmware/src/core/sensors.cpp): the plant's lagged sensor pressure and the firmware's
first-order filter (filter_tau at the 1 kHz tick). The 10-bit conversion is taken as the datasheet's ideal
transfer, round(V 1024 / Vref) (first step at 0.5 LSB; what both emulator backends deliver), so a dithered
reading carries no mean bias; a real ADC's offset error (+-2 LSB) is a sensor offset to the diagnosis.
Output candidates then act on these signals."""
from __future__ import annotations

import copy

import numpy as np
from scipy.signal import lfilter

from ..plant import Override, Plant, PlantConfig
from ..plant import layout as L
from .logdata import LogData
from .pwm import TICK, coil_sequence, duty_at_ticks, timing


class Simulator:
    """Replays one log (or its first `seconds`) for a plant config and parameter overrides."""

    def __init__(self, log: LogData, config: PlantConfig, substep: float | None = None):
        self.substep = substep or config.max_substep
        self.log = log
        self.config = copy.deepcopy(config)
        self.config.channels = log.channels
        self.config.sensor.noise = 0.0
        if substep:
            self.config.max_substep = substep
        self.n_ticks = int(np.floor(log.time[-1] / TICK)) + 2
        self.shift = 0
        self.supply0 = 0.0             # Pa gauge in the supply when the log starts (set by the dataset)
        self.interpolate = False       # rebuild recomputed (PID) duties by interpolation instead of holding
        self.bracket = 0               # -1 / +1: rebuild them from the lower / higher neighbouring row instead
        self.duty_ticks = duty_at_ticks(log.time, log.duty, self.n_ticks)
        self.pump_ticks = duty_at_ticks(log.time, log.pump[:, None], self.n_ticks)[:, 0]
        self.period, self.min_pulse = timing(log.settings)
        self.phase = np.zeros(log.channels, dtype=int)
        self._coil_cache: dict = {}
        self.sample_tick = np.clip(np.round(log.time / TICK).astype(int), 0, self.n_ticks - 1)
        tau = log.settings.get("filter_tau", 0.002)
        self.alpha = int(1024.0 * TICK / (tau + TICK) + 0.5) / 1024.0
        self.plant = Plant(self.config)
        self._coils = None

    # Coil sequence (n_ticks, n) for the current phases (one column per channel, cached per phase).
    def coils(self) -> np.ndarray:
        if self._coils is None:
            cols = []
            for c in range(self.log.channels):
                key = (c, int(self.phase[c]), self.shift, self.interpolate, self.bracket)
                if key not in self._coil_cache:
                    if len(self._coil_cache) > 32 * self.log.channels:
                        self._coil_cache.clear()
                    self._coil_cache[key] = coil_sequence(self.duty_ticks[:, c], self.period, self.min_pulse,
                                                          int(self.phase[c]))
                cols.append(self._coil_cache[key])
            self._coils = np.stack(cols, axis=1)
        return self._coils

    def set_phase(self, phase) -> None:
        phase = np.asarray(phase, dtype=int) % self.period
        if self._coils is not None and np.array_equal(phase, self.phase):
            return
        self.phase = phase
        self._coils = None

    # Moves every logged command change by `ticks` (the frame-timing sensitivity of the replay); with
    # interpolate, the duty of rows the firmware recomputes every tick is interpolated between rows; with
    # bracket -1 / +1 it is the lower / higher of the two rows around the tick (duty_at_ticks).
    def set_shift(self, ticks: int, interpolate: bool = False, bracket: int = 0) -> None:
        if ticks == self.shift and interpolate == self.interpolate and bracket == self.bracket:
            return
        self.shift, self.interpolate, self.bracket = int(ticks), bool(interpolate), int(bracket)
        off = self.shift * TICK
        self.duty_ticks = duty_at_ticks(self.log.time, self.log.duty, self.n_ticks, off,
                                        self.log.continuous if interpolate or bracket else None, self.bracket)
        self.pump_ticks = duty_at_ticks(self.log.time, self.log.pump[:, None], self.n_ticks, off)[:, 0]
        self._coils = None

    # Replays ticks [0, n_ticks) with global config edits {path: value} and per-channel overrides
    # {path: [value per channel]}; returns tick-rate arrays: reading (Pa), angle (rad), supply (Pa).
    def run(self, global_edits: dict | None = None, channel_edits: dict | None = None,
            n_ticks: int | None = None, substep: float | None = None) -> dict:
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
        out = self.plant.replay(t, self.coils()[:n_ticks], self.pump_ticks[:n_ticks])
        sc = cfg_new.sensor
        plag = (out["sensor_volts"] / out["vcc"][:, None] - sc.offset) / sc.gain
        # reading at tick k is the sensor at the start of the tick = end of tick k-1
        plag = np.vstack([np.zeros((1, plag.shape[1])), plag[:-1]])
        a = self.alpha
        reading = lfilter([a], [1.0, -(1.0 - a)], plag, axis=0)
        ps = np.concatenate([[0.0], out["supply_pressure"][:-1]])
        supply = lfilter([a], [1.0, -(1.0 - a)], ps)
        return {"reading": reading, "angle": out["angle"], "supply": supply, "n_ticks": n_ticks}


# Sets a dotted config path, scaling when the value is given as ("scale", factor).
def _set(cfg, path: str, value) -> None:
    from ..plant.effects import set_path
    set_path(cfg, path, value)
