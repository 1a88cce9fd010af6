"""The data the diagnosis compares: logs with fitting and held-out rows (split.py), their nuisance (nuisance.py)
and floor (floor.py), and the replayed signals and normalised residual of a model (a list of candidate effects
with parameter values)."""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import uniform_filter1d

from ..errors import SoftgripError
from ..firmware_rules import TICK
from ..plant import PlantConfig
from .floor import model_error, noise_floor
from .logdata import LogData
from .nuisance import Nuisance, fit_nuisance
from .simulate import Simulator
from .split import assign, block_length, row_masks, valid_rows

SIGNALS = ("pressure", "angle", "supply")


@dataclass
class Entry:
    """One log in the dataset: its data, its simulator, the fitting and scoring rows, the nominal nuisance and the
    model-error terms per signal.
    """
    log: LogData
    sim: Simulator
    fit: np.ndarray        # (N,) bool rows used for fitting
    hold: np.ndarray       # (N,) bool rows used for scoring
    fit_ticks: int         # ticks a fitting replay needs
    nuis0: Nuisance = None # nuisance fitted with the nominal model
    corr: dict = None      # tick-level discretisation correction per signal (added to every replay)
    var: dict = None       # row-level model-uncertainty variance per signal (frame timing, discretisation)
    valid: dict = None     # per signal (N, n or 1) bool: the measurement and its whole PWM-period average exist


class Dataset:
    """Fitting and held-out data; `residual(model, role)` is the normalised residual vector."""

    def __init__(self, logs: list[LogData], holdout: list[LogData], config: PlantConfig,
                 fit_seconds: float = 120.0, substep: float = 0.5e-3):
        self.config = copy.deepcopy(config)
        self.entries: list[Entry] = []
        pairs, self.split = assign(logs, holdout, fit_seconds)
        chans = {lg.channels for lg, _ in pairs}
        if len(chans) != 1:
            raise SoftgripError(f"the logs have different channel counts: {sorted(chans)}")
        self.channels = chans.pop()
        plant = None                   # one plant for every log (its angle tables take a while to build)
        for lg, role in pairs:
            sim = Simulator(lg, self.config, substep=min(self.config.max_substep, substep), plant=plant)
            plant = sim.plant
            fit, hold = row_masks(lg, role, fit_seconds)
            last = np.flatnonzero(fit)
            fit_ticks = int(sim.sample_tick[last[-1]]) + 2 if len(last) else 0
            self.entries.append(Entry(lg, sim, fit, hold, fit_ticks, valid=valid_rows(lg, sim.period, lg.rate)))
        self.active = np.zeros(self.channels, dtype=bool)
        for e in self.entries:
            self.active |= e.log.active()
        self.has = {"pressure": True,
                    "angle": any(e.log.angle is not None for e in self.entries),
                    "supply": all(e.log.supply is not None for e in self.entries)}
        self.hold_seconds = float(sum(e.hold.sum() / e.log.rate for e in self.entries))
        self.block = block_length(self.hold_seconds)
        self.period_rows = [max(1, int(round(e.log.rate * e.sim.period * TICK))) for e in self.entries]
        self._cache: dict = {}
        self._fixed: dict = {}         # measured period means and residual scales (clear_cache forgets them too)
        for e, nu in zip(self.entries, fit_nuisance(self)):
            e.nuis0 = nu
        self.clear_cache()
        self.floor, self.noise = noise_floor(self)
        model_error(self)

    def clear_cache(self) -> None:
        """Forgets every cached replay."""
        self._cache.clear()
        self._fixed.clear()

    # Period average (period_rows) of a measured signal over its first n rows (a replay's rows are always the
    # first n: the sample ticks rise), computed once.
    def _measured_mean(self, k: int, s: str, meas: np.ndarray, n: int) -> np.ndarray:
        key = ("mean", k, s, n)
        if key not in self._fixed:
            x = meas[:n]
            self._fixed[key] = _period_mean(x[:, None] if x.ndim == 1 else x, self.period_rows[k])
        return self._fixed[key]

    def fit_nuisance(self, model=(), start=None) -> list:
        """The nuisance of every log fitted for `model` (nuisance.fit_nuisance), from `start` if given."""
        return fit_nuisance(self, model, start)

    # --- replay and signals ------------------------------------------------------------------------
    def simulate(self, k: int, model, n_ticks: int | None = None, phase=None) -> dict:
        """Simulated signals (pressure Pa gauge, angle rad, supply Pa gauge) at the log rows of entry k for a model
        (list of (Candidate, values)), over n_ticks 1 ms ticks, with the nuisance `phase` (None: the nominal fit's).
        """
        e = self.entries[k]
        nu = e.nuis0 if phase is None else phase
        ge, ce = {}, {}
        for cand, vals in model:
            if cand.edits is not None:
                g, c = cand.edits(vals, self.config)
                ge.update(g)
                ce.update(c)
        key = (k, n_ticks, nu.key(), tuple(sorted((p, float(v)) for p, v in ge.items())),
               tuple(sorted((p, tuple(np.round(np.asarray(v, dtype=float), 15))) for p, v in ce.items())))
        raw = self._cache.get(key)
        if raw is None:
            e.sim.set_shift(0, nu.interpolate)
            e.sim.set_phase(nu.phase)
            e.sim.supply0 = nu.supply0
            raw = e.sim.run(ge, {p: np.asarray(v, dtype=float) for p, v in ce.items()}, n_ticks,
                            supply=self.has["supply"])
            if e.corr is not None:
                n = raw["n_ticks"]
                raw = dict(raw, reading=raw["reading"] + e.corr["reading"][:n], angle=raw["angle"] + e.corr["angle"][:n],
                           supply=None if raw["supply"] is None else raw["supply"] + e.corr["supply"][:n])
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = raw
        n = raw["n_ticks"]
        ctx = {"dt_tick": TICK, "dt_sample": 1.0 / e.log.rate, "p_zero": e.log.setting("sensor_zero") /
               e.log.setting("sensor_slope")}
        tick = {"pressure": raw["reading"]}
        for cand, vals in model:
            if cand.apply is not None and cand.stage == "tick":
                ctx["pump"] = e.sim.pump_ticks[:n]
                cand.apply(tick, vals, ctx)
        rows = np.flatnonzero(e.sim.sample_tick < n)
        idx = e.sim.sample_tick[rows]
        sig = {"pressure": tick["pressure"][idx], "angle": raw["angle"][idx],
               "supply": None if raw["supply"] is None else raw["supply"][idx]}
        ctx["angle_qs"] = lambda: quasi_static_angle(e.sim.plant, raw["reading"][idx])
        ctx["pump"] = e.log.pump[rows]
        for cand, vals in model:
            if cand.apply is not None and cand.stage == "sample":
                cand.apply(sig, vals, ctx)
        sig["rows"] = rows
        return sig

    def compare(self, k: int, model, n_ticks: int | None = None, phase=None) -> dict:
        """Measured signals of entry k (rows), the simulated ones and both period-averaged (SI units)."""
        e = self.entries[k]
        sim = self.simulate(k, model, n_ticks, phase)
        rows = sim["rows"]
        m = self.period_rows[k]
        out = {"rows": rows}
        for s in SIGNALS:
            if not self.has[s]:
                continue
            meas = {"pressure": e.log.pressure, "angle": e.log.angle, "supply": e.log.supply}[s]
            if meas is None:
                continue
            simv = sim[s]
            if simv.ndim == 1:
                simv = simv[:, None]
            out[s] = (self._measured_mean(k, s, meas, len(rows)), uniform_filter1d(simv, m, axis=0, mode="nearest"))
        return out

    def residual(self, model, role: str, phases=None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Normalised residual (floor units) over the role's rows: vector, channel id per element (-1 shared), the row
        index and the entry of each element. phases: per entry, the Nuisance to replay with (None: the nominal
        fit's).
        """
        parts, chans, rowid, entry = [], [], [], []
        for k, e in enumerate(self.entries):
            mask = e.fit if role == "fit" else e.hold
            if not mask.any():
                continue
            cmp = self.compare(k, model, e.fit_ticks if role == "fit" else None, None if phases is None else phases[k])
            rows = cmp["rows"]
            sel = mask[rows]
            for s in SIGNALS:
                if s not in cmp:
                    continue
                meas, sim = cmp[s]
                r = (meas - sim) / self.scale(k, s, rows)
                # rows whose measurement (or its period average) is missing stay out: a fixed set per log,
                # so the residual keeps its length from one evaluation to the next
                ok = e.valid[s][rows]
                r = np.nan_to_num(r, nan=1e6, posinf=1e6, neginf=-1e6)
                for c in range(r.shape[1]):
                    if s != "supply" and not self.active[c]:
                        continue
                    use = sel & ok[:, c]
                    parts.append(r[use, c])
                    chans.append(np.full(use.sum(), -1 if s == "supply" else c))
                    rowid.append(rows[use])
                    entry.append(np.full(use.sum(), k))
        if not parts:
            return np.zeros(0), np.zeros(0, int), np.zeros(0, int), np.zeros(0, int)
        return np.concatenate(parts), np.concatenate(chans), np.concatenate(rowid), np.concatenate(entry)

    def scale(self, k: int, s: str, rows) -> np.ndarray:
        """Per-row scale (signal units: Pa, rad) of the residual of entry k: noise floor and model uncertainty combined.
        """
        e = self.entries[k]
        if e.var is None:
            return np.sqrt(self.floor[s] ** 2)
        key = ("scale", k, s)
        if key not in self._fixed:
            self._fixed[key] = np.sqrt(self.floor[s] ** 2 + e.var[s])
        return self._fixed[key][rows]

def quasi_static_angle(plant, p) -> np.ndarray:
    """Quasi-static angle (rad) per channel at gauge pressures p (Pa; rows, n_ch) from the plant's angle tables."""
    from ..plant import layout as L
    out = np.empty_like(p)
    for c in range(p.shape[1]):
        dp = plant.P[c, L.TABLE_DP]
        out[:, c] = np.sign(p[:, c]) * np.interp(np.abs(p[:, c]), np.arange(L.TABLE_N) * dp, plant.T[c])
    return out


# Period average of a measured signal (m rows), ignoring missing values.
def _period_mean(x: np.ndarray, m: int) -> np.ndarray:
    fin = np.isfinite(x)
    tot = uniform_filter1d(np.where(fin, x, 0.0), m, axis=0, mode="nearest")
    cnt = uniform_filter1d(fin.astype(float), m, axis=0, mode="nearest")
    return np.where(cnt > 0, tot / np.maximum(cnt, 1e-12), 0.0)


