"""The nuisance of each log: what it does not record but the replay needs -- the soft-PWM phase per channel, the
supply pressure when it starts, and for closed-loop rows the rule that rebuilds the duty latched at a period start."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..firmware_rules import TICK
from .split import WARMUP

PHASE_WINDOW = 20.0   # s of each log used to fit the nuisance (PWM phase, initial supply pressure)
SUPPLY_GRID = 7       # grid points 0..pump dead-head of the initial supply pressure search
LOCAL_TICKS = 5       # ticks a phase may move when refitted with a candidate


@dataclass
class Nuisance:
    """What a log does not record but the replay needs: the soft-PWM phase per channel (ticks from the first
    row to a period start), the supply pressure (Pa gauge) when the log starts and, for closed-loop rows
    (duty recomputed every tick, logged every few), whether the duty latched at a period start is better
    rebuilt by holding the next row's value or by interpolating between rows."""
    phase: np.ndarray
    supply0: float = 0.0
    interpolate: bool = False

    def key(self) -> tuple:
        """A hashable key of the nuisance: the phases (ticks), the initial supply rounded to 1 Pa, the duty rule."""
        return tuple(int(x) for x in self.phase) + (round(float(self.supply0)), bool(self.interpolate))

    def same(self, other: "Nuisance") -> bool:
        """True when both nuisances have the same key."""
        return self.key() == other.key()


def fit_nuisance(ds, model=(), start=None) -> list:
    """Fits each log's Nuisance for `model` on its first PHASE_WINDOW seconds: the soft-PWM phase per channel (grid,
    then 1-tick refinement; for closed-loop logs with both duty rebuild rules, keeping the better), then the initial
    supply pressure (Pa gauge; grid, then Brent; kept at 0 unless that helps by more than 2 %). The nominal model's
    become each entry's nuis0. From `start` (a refit with a candidate) only the phase moves, by up to LOCAL_TICKS,
    with the start's duty rule and initial supply.
    """
    out = []
    for k, e in enumerate(ds.entries):
        P = e.sim.period
        n_ticks = min(e.sim.n_ticks, int(PHASE_WINDOW / TICK))
        rows = np.flatnonzero((e.sim.sample_tick < n_ticks) & (e.log.time >= WARMUP))
        nu0 = Nuisance(np.zeros(ds.channels, dtype=int)) if start is None else start[k]
        if len(rows) < 10 or P <= 1:
            out.append(nu0)
            continue
        s0 = nu0.supply0
        if start is not None:
            best = _refine(ds, k, model, n_ticks, nu0, LOCAL_TICKS)
            out.append(Nuisance(best, s0, nu0.interpolate))
            continue
        rules = (False, True) if e.log.continuous is not None and e.log.continuous.any() else (False,)
        fits = [_fit_phase(ds, k, model, n_ticks, s0, interp) for interp in rules]
        best, cur, interp, cost = min(fits, key=lambda f: float(np.sum(f[1][ds.active])))
        out.append(Nuisance(best, _fit_supply0(ds, lambda p0: float(np.sum(cost(best, p0)[ds.active]))), interp))
    return out

# Soft-PWM phase per channel for one duty rebuild rule: grid, then 1-tick refinement. Returns
# (phase, cost per channel, rule, cost function).
def _fit_phase(ds, k: int, model, n_ticks: int, s0: float, interp: bool):
    e = ds.entries[k]
    P = e.sim.period

    def cost(phase, supply0=None):
        sig = ds.simulate(k, model, n_ticks, Nuisance(np.asarray(phase, dtype=int),
                                                         s0 if supply0 is None else supply0, interp))
        use = e.log.time[sig["rows"]] >= WARMUP
        r = e.log.pressure[sig["rows"][use]] - sig["pressure"][use]
        return np.nanmean(r * r, axis=0)

    step = max(1, P // 10)
    grid = list(range(0, P, step))
    costs = np.array([cost(np.full(ds.channels, g)) for g in grid])
    best = np.array(grid)[np.argmin(costs, axis=0)]
    best, cur = _walk(cost, best, step - 1, P)
    return best, cur, interp, cost


# Each channel's phase moved by -reach..reach ticks (all channels tried together, each keeps what helps it).
def _walk(cost, best, reach: int, period: int):
    cur = cost(best)
    for d in [x for x in range(-reach, reach + 1) if x != 0]:
        trial = (best + d) % period
        c2 = cost(trial)
        better = c2 < cur
        best = np.where(better, trial, best)
        cur = np.where(better, c2, cur)
    return best, cur


# The phase of `nu` refined by up to `reach` ticks for `model`.
def _refine(ds, k: int, model, n_ticks: int, nu: Nuisance, reach: int) -> np.ndarray:
    e = ds.entries[k]

    def cost(phase):
        sig = ds.simulate(k, model, n_ticks, Nuisance(np.asarray(phase, dtype=int), nu.supply0, nu.interpolate))
        use = e.log.time[sig["rows"]] >= WARMUP
        r = e.log.pressure[sig["rows"][use]] - sig["pressure"][use]
        return np.nanmean(r * r, axis=0)

    return _walk(cost, np.asarray(nu.phase, dtype=int), reach, e.sim.period)[0]

# Initial supply pressure (Pa gauge) minimising cost(p0): 0 unless a grid + Brent search does 2 % better.
def _fit_supply0(ds, cost) -> float:
    from scipy.optimize import minimize_scalar
    grid = np.linspace(0.0, ds.config.pump.max_pressure, SUPPLY_GRID)
    costs = [cost(g) for g in grid]
    j = int(np.argmin(costs))
    if j == 0:
        return 0.0
    res = minimize_scalar(cost, bounds=(grid[j - 1], grid[min(j + 1, len(grid) - 1)]), method="bounded",
                          options={"xatol": 2e3, "maxiter": 8})
    return float(res.x) if res.fun < 0.98 * costs[0] else 0.0

