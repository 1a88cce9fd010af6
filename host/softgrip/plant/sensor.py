"""MPX5700GP-class ratiometric pressure sensor: Vout = Vs (offset + gain P) (datasheet transfer function,
offset 0.04, gain 0.0012858 per kPa), plus noise, a first-order lag (in the kernel) and output rails.
Quantisation belongs to the ADC: the emulator quantises; `adc_counts` is the helper for it."""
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


def adc_counts(v, vref=5.0, bits=10):
    """ADC counts of voltage v (V) against reference vref (V): floor(v / vref * 2**bits), clipped to 0..2**bits - 1."""
    full = 1 << bits
    return np.clip(np.floor(np.asarray(v, dtype=float) / vref * full), 0, full - 1).astype(np.int64)
