"""MPX5700GP-class ratiometric pressure sensor: Vout = Vs (offset + gain P) (datasheet transfer function,
offset 0.04, gain 0.0012858 per kPa), plus noise, a first-order lag (in the kernel) and output rails.
Quantisation belongs to the ADC, which the emulator models."""
from __future__ import annotations

import numpy as np

from .config import SensorConfig


def transfer(cfg: SensorConfig, p, vcc=None):
    """Sensor output (V) for gauge pressure p (Pa) at supply vcc (V), without noise, clipped to the rails."""
    vs = cfg.vcc if vcc is None else vcc
    v = vs * (cfg.offset + cfg.gain * np.asarray(p, dtype=float))
    return np.clip(v, cfg.v_min, vs - cfg.v_max_margin)


def inverse(cfg: SensorConfig, v, vcc=None):
    """Gauge pressure (Pa) that a reading v (V) stands for at supply vcc (V) (the firmware's inverse)."""
    vs = cfg.vcc if vcc is None else vcc
    return (np.asarray(v, dtype=float) / vs - cfg.offset) / cfg.gain

