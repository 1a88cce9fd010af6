"""Realistic duty experiments at the firmware's 1 kHz tick: steps, holds, ramps, sine sweeps, PWM duty
levels, rests, with pump-off spells."""
from __future__ import annotations

import numpy as np

TICK = 1e-3


def channel_profile(rng: np.random.Generator, seconds: float) -> np.ndarray:
    """Duty (n_ticks,) 0..1 per 1 ms tick for one channel: a random sequence of experiment segments filling `seconds` s.
    """
    out = []
    total = int(seconds / TICK)
    n = 0
    out.append(np.zeros(int(rng.uniform(0.5, 1.5) / TICK)))
    while sum(len(x) for x in out) < total:
        kind = rng.choice(["step", "hold", "ramp", "sweep", "pwm", "rest"], p=[0.22, 0.2, 0.16, 0.16, 0.18, 0.08])
        if kind == "step":
            seg = np.ones(int(rng.uniform(0.3, 1.0) / TICK))
        elif kind == "hold":
            seg = np.full(int(rng.uniform(2.0, 4.0) / TICK), rng.uniform(0.84, 0.95))
        elif kind == "ramp":
            m = int(rng.uniform(2.5, 4.0) / TICK)
            seg = np.linspace(rng.uniform(0.6, 0.8), rng.uniform(0.93, 0.98), m)
        elif kind == "sweep":
            m = int(rng.uniform(4.0, 6.0) / TICK)
            tt = np.arange(m) * TICK
            f0, f1 = 0.2, rng.uniform(1.0, 2.5)
            phase = 2 * np.pi * (f0 * tt + (f1 - f0) * tt ** 2 / (2 * tt[-1]))
            seg = np.clip(0.895 + 0.065 * np.sin(phase), 0, 1)
        elif kind == "pwm":
            seg = np.concatenate([np.full(int(1.5 / TICK), rng.uniform(0.8, 0.96)) for _ in range(3)])
        else:
            seg = np.zeros(int(rng.uniform(1.0, 2.0) / TICK))
        out.append(seg)
        out.append(np.zeros(int(rng.uniform(1.2, 2.0) / TICK)))
        n += 1
    return np.concatenate(out)[:total]


def experiment(rng: np.random.Generator, seconds: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Duty (n_ticks, n) 0..1 and pump (n_ticks,) 0/1 per 1 ms tick for a log of `seconds` s with n channels."""
    duty = np.stack([channel_profile(rng, seconds) for _ in range(n)], axis=1)
    total = duty.shape[0]
    pump = np.ones(total)
    t = rng.uniform(4.0, 8.0)
    while t < seconds - 2.0:
        a = int(t / TICK)
        pump[a:a + int(rng.uniform(1.0, 2.0) / TICK)] = 0.0
        t += rng.uniform(6.0, 12.0)
    return duty, pump
