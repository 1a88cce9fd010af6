"""The truth plant: softgrip.plant's nominal parameters run through truth_kernel.c with hidden effects.

The nominal arrays (P, GP, T) come from softgrip.plant.Plant so that a truth plant without effects is the
diagnosis model's plant; every hidden effect is implemented in truth_kernel.c, independently of the
diagnosis candidates (see docs/diagnosis.md, "Validation")."""
from __future__ import annotations

import math

import numpy as np

from ...plant import Plant, PlantConfig
from ...plant import layout as L
from .truth_build import load
from .truth_layout import NTG, NTP, TG, TG_NEUTRAL, TP, TP_NEUTRAL

TICK = 1e-3            # s, firmware tick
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

    # Runs the firmware + plant for duty (n_ticks, n) and pump (n_ticks,) at 1 kHz; samples every `decim` ticks.
    def run(self, duty, pump, settings: dict, rng: np.random.Generator, noise_v: float = 0.003,
            decim: int = 5, supply_fitted: bool = False) -> dict:
        duty = np.ascontiguousarray(duty, dtype=float).reshape(-1, self.n)
        n_ticks = len(duty)
        pump = np.ascontiguousarray(pump, dtype=float).reshape(n_ticks)
        tg = self.TG.copy()
        pwm_hz = float(settings.get("pwm_hz", 20.0))
        tg[TG["period"]] = max(2, int(1000.0 / pwm_hz + 0.5))
        tg[TG["minpulse"]] = min(int(float(settings.get("min_pulse", 0.004)) * 1000 + 0.5), int(tg[TG["period"]]) // 2)
        tau = float(settings.get("filter_tau", 0.002))
        tg[TG["alpha"]] = int(1024.0 * TICK / (tau + TICK) + 0.5) / 1024.0
        tg[TG["decim"]] = decim
        tg[TG["supply"]] = 1.0 if supply_fitted else 0.0
        tg[TG["zero"]] = self.cfg.sensor.offset
        tg[TG["slope"]] = self.cfg.sensor.gain
        tg[TG["t0"]] = self.cfg.temperature
        tg[TG["h"]] = STEP
        noise = np.ascontiguousarray(rng.normal(0.0, noise_v, (n_ticks, self.n + 1)))
        n_out = math.ceil(n_ticks / decim)
        o_p, o_th, o_duty, o_true = (np.zeros((n_out, self.n)) for _ in range(4))
        o_ps = np.zeros(n_out)
        got = load().truth_run(self.n, n_ticks, np.ascontiguousarray(self.P), np.ascontiguousarray(self.GP),
                               np.ascontiguousarray(self.T), np.ascontiguousarray(self.TP), tg, duty, pump, noise,
                               o_p, o_th, o_ps, o_duty, o_true)
        if got < 0:
            raise ValueError("truth kernel: too many channels")
        t = np.arange(n_out) * decim * TICK
        return {"time": t, "pressure": o_p, "angle": o_th, "supply": o_ps, "duty": o_duty,
                "pump": pump[::decim][:n_out], "true_pressure": o_true}
