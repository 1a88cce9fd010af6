"""A replay at 1 ms ticks through the plant kernel's batch entry (sg_replay) with command arrays the caller prepared
once, and the plant's sensor transfer (Plant.sensor_transfer) without noise: what Plant.replay returns for such a
plant, without its per-call conversions and noise draws. Plant.replay is used instead whenever the plant has something
this path does not model (faults, effects that act per step or on the outputs, sensor noise, no C kernel)."""
from __future__ import annotations

import numpy as np

from ..plant import ckernel


def direct_ok(plant) -> bool:
    """True when `plant` can be replayed by replay_ticks: C kernel, no faults, only effects that configure, no
    sensor noise."""
    if plant.kernel != "c" or plant.faults:
        return False
    if any(hasattr(e, a) for e in plant.effects for a in ("command", "state", "output")):
        return False
    return all(cc.sensor.noise == 0.0 for cc in plant.channel_configs)


def replay_ticks(plant, dts: np.ndarray, valves: np.ndarray, pump: np.ndarray, exhaust: np.ndarray | None) -> dict:
    """Replays n steps of lengths dts (s) from the plant's current state: valves (n, ch) uint8, pump (n,) 0..1 float64,
    exhaust (n, ch) uint8 or None, all C-contiguous. Returns per step, at its end: the sensor reading as a fraction of
    vcc times 1024 ("raw", (n, ch)), angle (rad, (n, ch)) and supply pressure (Pa gauge, (n,)).
    """
    n_steps, n = len(dts), plant.n
    out_p = np.empty((n_steps, n))
    out_lag, out_th, out_ps = np.empty_like(out_p), np.empty_like(out_p), np.empty(n_steps)
    ckernel.load().sg_replay(n_steps, n, dts, valves.ctypes.data, None if exhaust is None else exhaust.ctypes.data,
                             pump, plant.GP, plant.P, plant.T, plant.S, plant.GS, out_p, out_lag, out_th, out_ps)
    vcc = plant.sense_inputs()[1]
    return {"raw": 1024.0 * plant.sensor_transfer(out_lag) / vcc, "angle": out_th, "supply_pressure": out_ps}
