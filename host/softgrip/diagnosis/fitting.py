"""Fits the parameters of a set of candidate effects on the fitting rows (scipy least squares) and
scores the fitted model on the held-out rows."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from .candidates import Candidate
from .dataset import Dataset

PHASE_ROUNDS = 2       # PWM-phase refits alternating with the parameter fit
REFIT_NFEV = 6         # least-squares evaluations after a phase refit


@dataclass
class Fitted:
    """One fitted model: its candidates and values (SI units), normalised RMS on the fitting and held-out rows, free
    parameters, evaluations, per-log nuisance and significance against the nominal model.
    """
    candidates: list
    values: list                    # per candidate: {param: float or per-channel array}
    fit_rms: float                  # normalised RMS on the fitting rows
    hold_rms: float                 # normalised RMS on the held-out rows
    n_free: int
    evaluations: int
    hold_blocks: np.ndarray = field(default=None, repr=False)   # per held-out block: sum of squares
    phases: list = field(default=None, repr=False)               # per log: dataset.Nuisance (PWM phase, supply)
    vs_base: tuple = (False, 0.0, 1.0)   # against the nominal model: (significant, held-out shrink, p-value)

    @property
    def names(self) -> list[str]:
        """Names of the model's candidates."""
        return [c.name for c in self.candidates]

    @property
    def model(self) -> list:
        """The model as (Candidate, values) pairs."""
        return list(zip(self.candidates, self.values))

    @property
    def score(self) -> float:
        """Ranking score: held-out RMS (floor units) with a small complexity penalty per free parameter."""
        return self.hold_rms * (1.0 + 0.02 * self.n_free)


# Slots of free parameters: (candidate index, Param, channel or None).
def _slots(cands: list[Candidate], active: np.ndarray, free_from: int = 0):
    out = []
    for i, c in enumerate(cands):
        if i < free_from:
            continue
        for p in c.params:
            if p.scope == "global":
                out.append((i, p, None))
            else:
                out += [(i, p, ch) for ch in np.flatnonzero(active)]
    return out


# Parameter dicts for x (inactive channels stay neutral).
def _values(cands, slots, x, n_ch, start=None):
    vals = []
    for i, c in enumerate(cands):
        d = {}
        for p in c.params:
            base = start[i].get(p.name) if start and i < len(start) and start[i] else None
            if p.scope == "global":
                d[p.name] = float(base) if base is not None else p.neutral
            else:
                d[p.name] = np.array(base, dtype=float) if base is not None else np.full(n_ch, p.neutral)
        vals.append(d)
    for (i, p, ch), xv in zip(slots, x):
        if ch is None:
            vals[i][p.name] = float(xv)
        else:
            vals[i][p.name] = vals[i][p.name].copy()
            vals[i][p.name][ch] = xv
    return vals


def fit(ds: Dataset, cands: list[Candidate], start: list | None = None, max_nfev: int = 10,
        free_from: int = 0, phases: list | None = None, role: str = "fit", local: bool = False) -> Fitted:
    """Fits candidates (joint parameters) starting from `start` values (or neutral); returns a Fitted. free_from:
    candidates before this index keep their `start` values (forward selection adds one effect). Each log's PWM phase
    is refitted with a candidate that retimes the response (PHASE_ROUNDS alternations). role "hold" fits on the held-
    out rows instead (the transfer check: how much better would they be fitted there); local: from `start` only,
    nuisance kept (no declared start points, no phase refits).
    """
    phases = [e.nuis0 for e in ds.entries] if phases is None else list(phases)
    slots = _slots(cands, ds.active, free_from)
    n_ch = ds.channels
    lo = np.array([p.lo for _, p, _ in slots])
    hi = np.array([p.hi for _, p, _ in slots])
    xs = np.array([p.scale or (p.hi - p.lo) / 4.0 for _, p, _ in slots])
    x0 = []
    for i, p, ch in slots:
        v = start[i].get(p.name) if start and i < len(start) and start[i] else None
        if v is None:
            v = p.neutral
            if v <= p.lo or v >= p.hi:      # an effect absent at a bound: start a little inside
                f = 0.2 * (p.scale or 0.25 * (p.hi - p.lo))
                v = p.lo + f if v <= p.lo else p.hi - f
        else:
            v = v if ch is None else np.asarray(v)[ch]
        x0.append(float(v))
    x0 = np.clip(np.array(x0), lo, hi)
    if not local:
        x0 = _best_start(ds, cands, slots, x0, lo, hi, n_ch, start, phases, free_from, role)
    evals = [0]
    cache = {}

    def fun(x):
        key = x.tobytes()
        if key not in cache:
            evals[0] += 1
            cache.clear() if len(cache) > 8 else None
            cache[key] = ds.residual(list(zip(cands, _values(cands, slots, x, n_ch, start))), role, phases)
        return cache[key][0]

    # Block-diagonal Jacobian by forward differences: a per-channel parameter is perturbed on every active
    # channel at once and each channel's residual is credited to its own parameter. (Plant effects also
    # couple the channels through the shared supply; the objective has that coupling, the step ignores it.)
    def jac(x):
        r0 = fun(x)
        chan = cache[x.tobytes()][1]
        J = np.zeros((len(r0), len(x)))
        groups = {}
        for j, (i, p, ch) in enumerate(slots):
            groups.setdefault((i, p.name), []).append(j)
        for js in groups.values():
            step = np.zeros(len(x))
            for j in js:
                h = 1e-2 * xs[j]
                step[j] = h if x[j] + h <= hi[j] else -h
            r1 = fun(x + step)
            d = r1 - r0
            for j in js:
                ch = slots[j][2]
                if ch is None or len(js) == 1:
                    J[:, j] = d / step[j]
                else:
                    mask = chan == ch
                    J[mask, j] = d[mask] / step[j]
                    shared = chan == -1
                    J[shared, j] = d[shared] / step[j] / (len(js) if len(js) > 1 else 1)
        return J

    x = x0
    rounds = PHASE_ROUNDS if any(c.retime for c in cands[free_from:]) else 0
    if len(slots):
        for rnd in range(rounds + 1):
            # solved in units of each parameter's typical size (scipy's xtol test is not scale-aware)
            sol = least_squares(lambda z: fun(z * xs), x / xs, jac=lambda z: jac(z * xs) * xs,
                                bounds=(lo / xs, hi / xs), method="trf",
                                max_nfev=max_nfev if rnd == 0 else REFIT_NFEV, xtol=1e-3, ftol=1e-4)
            x = np.clip(sol.x * xs, lo, hi)
            if rnd == rounds or local:
                break
            new = ds.fit_nuisance(list(zip(cands, _values(cands, slots, x, n_ch, start))), start=phases)
            if all(a.same(b) for a, b in zip(new, phases)):
                break
            phases = new
            cache.clear()
    vals = _values(cands, slots, x, n_ch, start)
    model = list(zip(cands, vals))
    rf = ds.residual(model, "fit", phases)[0]
    rh, _, rows, ent = ds.residual(model, "hold", phases)
    n_free = len(_slots(cands, ds.active))
    return Fitted(list(cands), vals, _rms(rf), _rms(rh), n_free, evals[0], _blocks(ds, rh, rows, ent), phases)


# The best of x0 and the free candidates' declared start points. The channels share the supply, so each start
# is tried on one channel at a time from x0; then the best start of every channel that gained is combined,
# and the combination is kept if it beats the best single trial (a greedy pass from the best so far lets an
# unaffected channel's compensation for the shared supply hide the affected channel's start).
def _best_start(ds, cands, slots, x0, lo, hi, n_ch, start, phases, free_from, role="fit"):
    def cost(x):
        r = ds.residual(list(zip(cands, _values(cands, slots, x, n_ch, start))), role, phases)[0]
        return float(np.sum(r * r))

    groups = {}
    for j, (k, p, ch) in enumerate(slots):
        if k >= free_from and cands[k].starts:
            groups.setdefault((k, ch), []).append(j)
    if not groups:
        return x0
    c0 = cost(x0)
    best, c_best = x0.copy(), c0
    combined = x0.copy()
    for (k, ch), js in groups.items():
        g_best, g_cost = None, c0
        for st in cands[k].starts:
            x = x0.copy()
            for j in js:
                if slots[j][1].name in st:
                    x[j] = st[slots[j][1].name]
            x = np.clip(x, lo, hi)
            c = cost(x)
            if c < g_cost:
                g_best, g_cost = x, c
            if c < c_best:
                best, c_best = x, c
        if g_best is not None:
            combined[js] = g_best[js]
    if len(groups) > 1 and not np.array_equal(combined, best):
        c = cost(combined)
        if c < c_best:
            best = combined
    return best


def _rms(r: np.ndarray) -> float:
    return float(np.sqrt(np.mean(r * r))) if len(r) else float("nan")


# Sum of squares of the held-out residual per time block of ds.block seconds (per log).
def _blocks(ds: Dataset, r, rows, ent) -> np.ndarray:
    if not len(r):
        return np.zeros(0)
    key = np.zeros(len(r), dtype=np.int64)
    for k in range(len(ds.entries)):
        sel = ent == k
        key[sel] = k * 100000 + (ds.entries[k].log.time[rows[sel]] // ds.block).astype(int)
    _, inv = np.unique(key, return_inverse=True)
    return np.bincount(inv, weights=r * r)
