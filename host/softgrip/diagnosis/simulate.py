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
from ..plant.plant import replay_step_lengths
from ..plant import layout as L
from .commands import duty_at_ticks
from .kernel_replay import direct_ok, replay_ticks
from .logdata import LogData


class Simulator:
    """Replays one log (or its first ticks) for a plant config and parameter overrides."""

    def __init__(self, log: LogData, config: PlantConfig, substep: float | None = None, plant: Plant | None = None):
        """Prepares the replay of `log` for `config` at plant sub-step `substep` (s). plant: a Plant another Simulator
        of the same config, channel count and sub-step made, to share (every run rebuilds and resets it).
        """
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
        self.plant = plant if plant is not None else Plant(self.config)
        self._coils = None
        self._coils_u8 = None          # the current coils as C-contiguous uint8 (the kernel's batch entry)
        self._config_cache: dict = {}
        self._dts: dict = {}           # step lengths per replay length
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
        self._coils_u8 = None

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
        self._pump = np.ascontiguousarray(np.clip(self.pump_ticks, 0.0, 1.0))
        self._coils = None
        self._coils_u8 = None

    def run(self, global_edits: dict | None = None, channel_edits: dict | None = None,
            n_ticks: int | None = None, substep: float | None = None, supply: bool = True) -> dict:
        """Replays ticks [0, n_ticks) with global config edits {path: value} and per-channel overrides {path: [value per
        channel]} (SI units), at plant sub-step substep (s); returns tick-rate arrays: reading (Pa gauge), angle
        (rad), supply (Pa gauge; None when `supply` is false: the supply sensor's reading is not wanted).
        """
        n_ticks = self.n_ticks if n_ticks is None else min(n_ticks, self.n_ticks)
        cfg_new = self._config(global_edits, substep or self.substep)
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
        raw, angle, ps = self._replay(n_ticks)
        # the reading of tick k is the sensor at the start of the tick = the end of tick k-1
        raw = np.vstack([raw[:1] * 0.0 + 1024.0 * cfg_new.sensor.offset, raw[:-1]])
        reading = self.rules.reading(raw)
        sc = cfg_new.sensor
        sup = None
        if supply:
            ps = np.concatenate([[0.0], ps[:-1]])
            sup = self.rules.reading(1024.0 * (sc.offset + sc.gain * ps), ch=None)
        return {"reading": reading, "angle": angle, "supply": sup, "n_ticks": n_ticks}

    # The config with global edits {path: value} at sub-step `substep` (s), kept for the next run with the same ones.
    def _config(self, global_edits: dict | None, substep: float):
        key = (substep, tuple(sorted((p, repr(v)) for p, v in (global_edits or {}).items())))
        cfg = self._config_cache.get(key)
        if cfg is None:
            cfg = copy.deepcopy(self.config)
            cfg.max_substep = substep
            for path, v in (global_edits or {}).items():
                _set(cfg, path, v)
            if len(self._config_cache) > 16:
                self._config_cache.clear()
            self._config_cache[key] = cfg
        return cfg

    # Replays the plant (rebuilt and reset) over ticks [0, n_ticks) with the current commands: the sensor reading at
    # the end of each tick in ADC counts of vcc (n_ticks, n), the angle (rad) and the supply pressure (Pa gauge).
    def _replay(self, n_ticks: int):
        sup, exh = self.coils()
        if direct_ok(self.plant):
            if n_ticks not in self._dts:
                self._dts[n_ticks] = replay_step_lengths(np.arange(n_ticks) * TICK)
            if self._coils_u8 is None:
                self._coils_u8 = (np.ascontiguousarray(sup, dtype=np.uint8),
                                  None if exh is None else np.ascontiguousarray(exh, dtype=np.uint8))
            su, eu = self._coils_u8
            out = replay_ticks(self.plant, self._dts[n_ticks], su[:n_ticks], self._pump[:n_ticks],
                               None if eu is None else eu[:n_ticks])
            return out["raw"], out["angle"], out["supply_pressure"]
        t = np.arange(n_ticks) * TICK
        out = self.plant.replay(t, sup[:n_ticks], self.pump_ticks[:n_ticks],
                                exhaust=None if exh is None else exh[:n_ticks])
        return 1024.0 * out["sensor_volts"] / out["vcc"][:, None], out["angle"], out["supply_pressure"]


# Sets a dotted config path, scaling when the value is given as ("scale", factor).
def _set(cfg, path: str, value) -> None:
    from ..plant.effects import set_path
    set_path(cfg, path, value)
