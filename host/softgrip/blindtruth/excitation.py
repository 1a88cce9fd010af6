"""Host command schedules for the blind logs: what a lab sends to the board (SET_DUTY, SET_PRESSURE, SET_MODE VENT),
as one command row per 1 ms tick and channel (mode -1 = nothing sent that tick)."""
from __future__ import annotations

import numpy as np

from .rigs import Rig

VENT, DUTY, PID, TRAJECTORY = 0, 1, 3, 4
FIT_KINDS = ("duty_steps", "pid_steps", "mixed_steps")
HELD_KINDS = ("pid_ramp", "duty_ramp", "pid_steps", "duty_steps", "trajectory")


def reachable_pressure(rig: Rig) -> float:
    """A setpoint ceiling the rig can hold (Pa gauge): below the supply, with headroom for PWM venting."""
    g = rig.glob
    if g["supply_kind"] == 1:
        top = 0.8 * g["p_set"]
    else:
        dead = g["p_atm"] * ((1 + 1 / g["eps"]) ** g["n_poly"]) - g["p_atm"]
        top = 0.75 * dead if g["exhaust_valves"] else min(0.5 * dead, 260e3)
    return float(min(top, 450e3))


class Schedule:
    """Host commands per 1 ms tick and channel: a mode (-1 = nothing sent) and its value (duty 0..1 or Pa gauge)."""
    def __init__(self, n_ticks: int, nch: int):
        self.mode = -np.ones((n_ticks, nch), dtype=np.int32)
        self.val = np.zeros((n_ticks, nch))
        self.n = n_ticks

    def send(self, t: float, ch: int, mode: int, value: float = 0.0):
        """Records a command at time t (s, rounded to the tick) for channel ch (0-based): mode and its value (duty 0..1
        or Pa gauge).
        """
        k = int(round(t * 1000.0))
        if 0 <= k < self.n:
            self.mode[k, ch] = mode
            self.val[k, ch] = value


def build(rig: Rig, kind: str, duration: float, preroll: float, rng: np.random.Generator) -> Schedule:
    """Schedule of `kind` for every channel: preroll seconds of VENT, then `duration` seconds of excitation."""
    sched = Schedule(int(round((preroll + duration) * 1000)), rig.nch)
    top = reachable_pressure(rig)
    hold = bool(rig.glob["exhaust_valves"])
    for c in range(rig.nch):
        sched.send(0.0, c, VENT)
        t = preroll + float(rng.uniform(0.2, 0.8))
        end = preroll + duration
        k = kind
        if k == "mixed_steps":
            k = "duty_steps" if c % 2 == 0 else "pid_steps"
        if k == "duty_ramp" and hold:
            k = "duty_steps"
        if k == "duty_steps":
            _duty_steps(sched, c, t, end, hold, rng)
        elif k == "pid_steps":
            _pid_steps(sched, c, t, end, top, rng)
        elif k == "duty_ramp":
            _duty_ramp(sched, c, t, end, rng)
        elif k == "pid_ramp":
            _pid_ramp(sched, c, t, end, top, rng)
        elif k == "trajectory":
            _trajectory(sched, c, t, end, top, rng)
        else:
            raise ValueError(f"unknown excitation {kind!r}")
    return sched


def _duty_steps(s: Schedule, c: int, t: float, end: float, hold: bool, rng):
    while t < end - 0.5:
        if hold:
            # fill with a PWM burst, hold with both valves shut, then vent
            s.send(t, c, DUTY, float(rng.uniform(0.15, 0.8)))
            t += float(rng.uniform(0.15, 0.8))
            s.send(t, c, DUTY, 0.0)
            t += float(rng.uniform(1.0, 3.0))
            if rng.random() < 0.6:
                s.send(t, c, VENT)
                t += float(rng.uniform(0.5, 1.5))
        else:
            s.send(t, c, DUTY, float(rng.uniform(0.1, 0.95)))
            t += float(rng.uniform(1.0, 3.0))
            if rng.random() < 0.4:
                s.send(t, c, VENT)
                t += float(rng.uniform(0.4, 1.2))
    s.send(end - 0.3, c, VENT)


def _pid_steps(s: Schedule, c: int, t: float, end: float, top: float, rng):
    while t < end - 0.5:
        s.send(t, c, PID, float(rng.uniform(25e3, top)))
        t += float(rng.uniform(1.5, 4.0))
        if rng.random() < 0.3:
            s.send(t, c, VENT)
            t += float(rng.uniform(0.4, 1.2))
    s.send(end - 0.3, c, VENT)


def _duty_ramp(s: Schedule, c: int, t: float, end: float, rng):
    while t < end - 1.0:
        period = float(rng.uniform(3.0, 8.0))
        dmax = float(rng.uniform(0.4, 1.0))
        n = int(period / 0.02)
        for i in range(n):
            ph = i / n
            d = dmax * (2 * ph if ph < 0.5 else 2 * (1 - ph))
            if t + i * 0.02 >= end - 0.5:
                break
            s.send(t + i * 0.02, c, DUTY, round(d, 4))
        t += period + float(rng.uniform(0.2, 1.0))
    s.send(end - 0.3, c, VENT)


def _pid_ramp(s: Schedule, c: int, t: float, end: float, top: float, rng):
    lo = float(rng.uniform(15e3, 50e3))
    hi = float(rng.uniform(0.5 * top, top))
    period = float(rng.uniform(2.5, 8.0))
    shape = rng.choice(["sine", "triangle"])
    t0 = t
    while t < end - 0.5:
        ph = ((t - t0) / period) % 1.0
        x = 0.5 - 0.5 * np.cos(2 * np.pi * ph) if shape == "sine" else (2 * ph if ph < 0.5 else 2 * (1 - ph))
        s.send(t, c, PID, lo + (hi - lo) * float(x))
        t += 0.02
    s.send(end - 0.3, c, VENT)


def _trajectory(s: Schedule, c: int, t: float, end: float, top: float, rng):
    """An on-board profile (TRAJECTORY mode): points in ms and 32 Pa steps, evaluated by the board every tick,
    repeated until the log ends, then VENT."""
    n = int(rng.integers(4, 10))
    times = np.cumsum(rng.uniform(0.3, 2.0, n))
    times = np.round(np.concatenate([[0.0], times]) * 1000.0) / 1000.0
    press = np.round(np.concatenate([[0.0], rng.uniform(20e3, top, n)]) / 32.0) * 32.0
    loop = times[-1]
    k0, k1 = int(round(t * 1000)), int(round((end - 0.3) * 1000))
    for k in range(k0, min(k1, s.n)):
        tau = ((k - k0) / 1000.0) % loop
        s.mode[k, c] = TRAJECTORY
        s.val[k, c] = float(np.interp(tau, times, press))
    s.send(end - 0.3, c, VENT)
