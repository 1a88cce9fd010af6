"""The truth plant: softgrip.plant's nominal parameters run through truth_kernel.c with hidden effects.

The nominal arrays (P, GP, T) come from softgrip.plant.Plant so that a truth plant without effects is the
diagnosis model's plant; every hidden effect is implemented in truth_kernel.c, independently of the
diagnosis candidates (see docs/diagnosis.md, "Validation"). The firmware around it -- valve driver, sensor
filter, transfer and calibration -- is the firmware's own code (softgrip.firmware_rules)."""
from __future__ import annotations


import numpy as np

from ...plant import Plant, PlantConfig
from ...firmware_rules import TICK, Rules
from .truth_build import load
from .truth_layout import NTG, NTP, TG, TG_NEUTRAL, TP, TP_NEUTRAL

STEP = 0.1e-3          # s, truth integration step


class TruthPlant:
    """Nominal plant + hidden effects: channel[i] and glob are dicts of truth_layout parameter values."""

    def __init__(self, cfg: PlantConfig, channel: list[dict] | None = None, glob: dict | None = None,
                 tables: np.ndarray | None = None):
        self.cfg = cfg
        self.n = int(cfg.channels)
        plant = Plant(cfg)
        self.P, self.GP = plant.P.copy(), plant.GP.copy()
        self.T = plant.T.copy() if tables is None else np.ascontiguousarray(tables, dtype=float)
        self.TP = np.zeros((self.n, NTP))
        for name, v in TP_NEUTRAL.items():
            self.TP[:, TP[name]] = v
        self.TP[:, TP["tube_vt"]] = cfg.tube.volume
        self.TP[:, TP["valve_c"]] = cfg.valve.conductance
        self.TP[:, TP["valve_ce"]] = cfg.valve.exhaust_conductance
        for c, d in enumerate(channel or []):
            for name, v in d.items():
                self.TP[c, TP[name]] = v
        self.TG = np.zeros(NTG)
        for name, v in TG_NEUTRAL.items():
            self.TG[TG[name]] = v
        for name, v in (glob or {}).items():
            self.TG[TG[name]] = v

    def run(self, duty, pump, settings: dict, rng: np.random.Generator, noise_v: float = 0.003,
            decim: int = 5, supply_fitted: bool = False) -> dict:
        """Runs the firmware + plant for duty (n_ticks, n) 0..1 and pump (n_ticks,) at 1 kHz; samples every `decim`
        ticks; noise_v is the sensor noise, V rms. The valve states come from the firmware's own driver and the
        readings go through its own sensor path (softgrip.firmware_rules) with these settings; each channel's PWM
        phase is its "phase" parameter. Returns time (s), pressure (Pa gauge), angle (rad), supply (Pa gauge) at the
        samples.
        """
        duty = np.ascontiguousarray(duty, dtype=float).reshape(-1, self.n)
        n_ticks = len(duty)
        pump = np.ascontiguousarray(pump, dtype=float).reshape(n_ticks)
        rules = Rules(settings, self.n)
        coils = rules.coils(duty, self.TP[:, TP["phase"]].astype(np.int32)).astype(float)
        tg = self.TG.copy()
        tg[TG["zero"]] = self.cfg.sensor.offset
        tg[TG["slope"]] = self.cfg.sensor.gain
        tg[TG["t0"]] = self.cfg.temperature
        tg[TG["h"]] = STEP
        noise = np.ascontiguousarray(rng.normal(0.0, noise_v, (n_ticks, self.n + 1)))
        o_raw = np.zeros((n_ticks, self.n + 1))
        o_th, o_true = np.zeros((n_ticks, self.n)), np.zeros((n_ticks, self.n))
        got = load().truth_run(self.n, n_ticks, np.ascontiguousarray(self.P), np.ascontiguousarray(self.GP),
                               np.ascontiguousarray(self.T), np.ascontiguousarray(self.TP), tg,
                               np.ascontiguousarray(coils), pump, noise, o_raw, o_th, o_true)
        if got < 0:
            raise ValueError("truth kernel: too many channels")
        p, ps = rules.sensors(o_raw[:, :self.n], o_raw[:, self.n] if supply_fitted else None)
        sl = slice(0, n_ticks, decim)
        n_out = len(range(0, n_ticks, decim))
        t = np.arange(n_out) * decim * TICK
        return {"time": t, "pressure": p[sl], "angle": o_th[sl], "supply": ps[sl] if supply_fitted else np.zeros(n_out),
                "duty": duty[sl], "pump": pump[sl], "true_pressure": o_true[sl]}
