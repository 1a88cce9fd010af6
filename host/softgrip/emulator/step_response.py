"""Step-response figures: 10-90 % rise time, overshoot, mean steady error, and the open-valve physical limit."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class StepMetrics:
    """Figures of a pressure step: 10-90 % rise time (s), overshoot (fraction of the step), steady error and ripple
    (Pa).
    """
    rise_time: float        # s, 10 % -> 90 % of the step
    overshoot: float        # fraction of the step above the setpoint (peak after the first 90 % crossing)
    steady_error: float     # Pa, mean(p) - setpoint over the steady window
    ripple: float           # Pa, peak-to-peak over the steady window


def crossing(t: np.ndarray, p: np.ndarray, level: float) -> float:
    """First time (s) the trace p reaches `level` (same unit as p, linear interpolation), or nan."""
    idx = np.nonzero(p >= level)[0]
    if len(idx) == 0:
        return float("nan")
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - p[i - 1]) * (t[i] - t[i - 1]) / (p[i] - p[i - 1]))


def step_metrics(t, p, setpoint: float, t0: float, steady: float = 1.0) -> StepMetrics:
    """Figures of a 0 -> setpoint (Pa gauge) step that started at t0 (s); the last `steady` seconds are the steady
    window.
    """
    t, p = np.asarray(t, float), np.asarray(p, float)
    sel = t >= t0
    t, p = t[sel], p[sel]
    t10, t90 = crossing(t, p, 0.1 * setpoint), crossing(t, p, 0.9 * setpoint)
    after = p[t >= t90] if not np.isnan(t90) else p[:0]
    overshoot = max(0.0, (float(after.max()) - setpoint) / setpoint) if len(after) else float("nan")
    win = p[t >= t[-1] - steady]
    return StepMetrics(rise_time=t90 - t10, overshoot=overshoot, steady_error=float(win.mean() - setpoint),
                       ripple=float(win.max() - win.min()))


def open_valve_rise_time(plant, setpoint: float, channel: int = 0, dt: float = 1e-4, t_max: float = 10.0,
                         exhaust_pairs: bool = False) -> float:
    """Open-valve 10-90 % rise time (s) to setpoint (Pa gauge) of a plant: supply valve held open, pump at full duty,
    stepped by dt (s) up to t_max (s) (the physical limit).
    """
    n = plant.n if hasattr(plant, "n") else len(plant.step(0.0, [False], 0.0).pressure)
    valves = [i == channel for i in range(n)]
    exhaust = [i != channel for i in range(n)] if exhaust_pairs else None   # plant flag: exhaust path open
    ts, ps = [0.0], [0.0]
    t = 0.0
    while t < t_max:
        out = plant.step(dt, valves, 1.0, exhaust)
        t += dt
        ts.append(t)
        ps.append(float(out.pressure[channel]))
        if ps[-1] >= 0.9 * setpoint:
            break
    ts, ps = np.array(ts), np.array(ps)
    return crossing(ts, ps, 0.9 * setpoint) - crossing(ts, ps, 0.1 * setpoint)


def clone_plant(plant):
    """A plant with the same config and the same state (supply charge, finger pressures) as `plant`, for what-ifs."""
    import copy
    twin = type(plant)(copy.deepcopy(plant.config))
    for fault in getattr(plant, "faults", []):
        twin._faults.append(copy.deepcopy(fault))
    twin.rebuild()
    twin.S[:] = plant.S
    twin.GS[:] = plant.GS
    return twin


@dataclass
class StepResult:
    """A PID step on the emulated board: its metrics, the open-valve rise time (s), and the trace (s since the step, Pa
    gauge).
    """
    metrics: StepMetrics
    open_valve_rise: float        # s, the physical limit from the same plant state
    t: np.ndarray                 # s since the step
    pressure: np.ndarray          # Pa, true pressure of the stepped channel

    @property
    def rise_ratio(self) -> float:
        """Rise time over the open-valve rise time (dimensionless)."""
        return self.metrics.rise_time / self.open_valve_rise


def run_step(emu, dev, ch: int, setpoint: float = 50e3, duration: float = 4.0, steady: float = 1.5) -> StepResult:
    """Runs a 0 -> setpoint (Pa gauge) PID step on channel `ch` (1-based) of an emulated board through `dev` for
    duration (s), and the open-valve limit on a twin of the plant taken at the instant of the step (valve open, pump
    at full duty); `steady` is the steady window, s.
    """
    twin_box = {}

    def start():
        twin_box["twin"] = clone_plant(emu.plant)
        emu.driver.trace = []
    emu.call(start)
    t0 = emu.emulated_time
    dev.set_pressure(ch, setpoint)
    emu.wait_emulated(duration)
    t, p = emu.stop_trace()
    pa = p[:, ch - 1]
    ref = open_valve_rise_time(twin_box["twin"], setpoint, channel=ch - 1, exhaust_pairs=emu.driver.exhaust_pairs)
    return StepResult(step_metrics(t, pa, setpoint, t0, steady), ref, t - t0, pa)
