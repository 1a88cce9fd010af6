"""The data the diagnosis compares: logs with fitting and held-out rows, their replays, the noise floor,
and the residual of a model (a list of candidate effects with parameter values)."""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import uniform_filter1d

from ..plant import PlantConfig
from .logdata import LogData
from ..firmware_rules import TICK
from .simulate import Simulator

WARMUP = 0.5          # s at the start of each log left out (the replay starts at rest)
PHASE_WINDOW = 20.0   # s of each log used to fit the nuisance (PWM phase, initial supply pressure)
SUPPLY_GRID = 7       # grid points 0..pump dead-head of the initial supply pressure search
JUMP_WINDOW = 0.015   # s after a duty jump to/from 0 or 1 left out (there the timing linearisation fails)
SHIFT_TICKS = 2       # ticks of the +- command shift that measures the frame-timing sensitivity
CORRECTION_DOUBT = 0.5  # share of the discretisation correction kept as model uncertainty
BLOCK = 2.0           # s, held-out blocks of the significance test (shorter for short held-out data)
MIN_BLOCK = 0.5       # s, the shortest block (several PWM periods and sensor time constants)
BLOCKS_WANTED = 12    # blocks the held-out data are cut into at least, while blocks stay >= MIN_BLOCK
SIGNALS = ("pressure", "angle", "supply")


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
        return tuple(int(x) for x in self.phase) + (round(float(self.supply0)), bool(self.interpolate))

    def same(self, other: "Nuisance") -> bool:
        return self.key() == other.key()


@dataclass
class Entry:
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
        self.split = ""
        if holdout:
            pairs = [(lg, "fit") for lg in logs] + [(lg, "hold") for lg in holdout]
            self.split = f"{len(logs)} fitting log(s), {len(holdout)} held-out log(s)"
        elif len(logs) >= 2:
            pairs = [(lg, "fit") for lg in logs[:-1]] + [(logs[-1], "hold")]
            self.split = f"{len(logs) - 1} fitting log(s); the last log ({logs[-1].name}) held out"
        else:
            pairs = [(logs[0], "split")]
            self.split = f"one log: fitted on the first part (up to {fit_seconds:.0f} s, at most half), scored on the rest"
        chans = {lg.channels for lg, _ in pairs}
        if len(chans) != 1:
            raise ValueError(f"the logs have different channel counts: {sorted(chans)}")
        self.channels = chans.pop()
        for lg, role in pairs:
            sim = Simulator(lg, self.config, substep=min(self.config.max_substep, substep))
            ok = (lg.time >= WARMUP) & ~_jump_rows(lg)
            if role == "fit":
                fit, hold = ok, np.zeros_like(ok)
            elif role == "hold":
                fit, hold = np.zeros_like(ok), ok
            else:
                cut = min(lg.duration / 2.0, fit_seconds)
                fit, hold = ok & (lg.time < cut), ok & (lg.time >= cut)
            last = np.flatnonzero(fit)
            fit_ticks = int(sim.sample_tick[last[-1]]) + 2 if len(last) else 0
            self.entries.append(Entry(lg, sim, fit, hold, fit_ticks, valid=_valid_rows(lg, sim.period, lg.rate)))
        self.active = np.zeros(self.channels, dtype=bool)
        for e in self.entries:
            self.active |= e.log.active()
        self.has = {"pressure": True,
                    "angle": any(e.log.angle is not None for e in self.entries),
                    "supply": all(e.log.supply is not None for e in self.entries)}
        self.hold_seconds = float(sum(e.hold.sum() / e.log.rate for e in self.entries))
        self.block = float(np.clip(self.hold_seconds / BLOCKS_WANTED, MIN_BLOCK, BLOCK))
        self.period_rows = [max(1, int(round(e.log.rate * e.sim.period * TICK))) for e in self.entries]
        self._cache: dict = {}
        for e, nu in zip(self.entries, self.fit_nuisance()):
            e.nuis0 = nu
        self._cache.clear()
        self.floor = self.noise_floor()
        self.model_error()

    # --- replay and signals ------------------------------------------------------------------------
    # Simulated signals at the log rows for a model (list of (Candidate, values)) and ticks n_ticks.
    def simulate(self, k: int, model, n_ticks: int | None = None, phase=None) -> dict:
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
            raw = e.sim.run(ge, {p: np.asarray(v, dtype=float) for p, v in ce.items()}, n_ticks)
            if e.corr is not None:
                n = raw["n_ticks"]
                raw = dict(raw, reading=raw["reading"] + e.corr["reading"][:n], angle=raw["angle"] + e.corr["angle"][:n],
                           supply=raw["supply"] + e.corr["supply"][:n])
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
        sig = {"pressure": tick["pressure"][idx], "angle": raw["angle"][idx], "supply": raw["supply"][idx]}
        ctx["angle_qs"] = lambda: quasi_static_angle(e.sim.plant, raw["reading"][idx])
        ctx["pump"] = e.log.pump[rows]
        for cand, vals in model:
            if cand.apply is not None and cand.stage == "sample":
                cand.apply(sig, vals, ctx)
        sig["rows"] = rows
        return sig

    # Measured signals of entry k (rows), the simulated ones and both period-averaged.
    def compare(self, k: int, model, n_ticks: int | None = None, phase=None) -> dict:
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
            meas = meas[rows]
            simv = sim[s]
            if meas.ndim == 1:
                meas, simv = meas[:, None], simv[:, None]
            out[s] = (_period_mean(meas, m), uniform_filter1d(simv, m, axis=0, mode="nearest"))
        return out

    # Normalised residual (floor units) over the role's rows: vector, channel id per element (-1 shared),
    # and the row index of each element.
    # phases: per entry, the Nuisance to replay with (None: the nominal fit's).
    def residual(self, model, role: str, phases=None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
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

    # --- nuisance: PWM phase, initial supply, noise floor ---------------------------------------------
    # Fits each log's Nuisance for `model` on its first PHASE_WINDOW seconds: the soft-PWM phase per channel
    # (grid, then 1-tick refinement; for closed-loop logs with both duty rebuild rules, keeping the better),
    # then the initial supply pressure (grid, then Brent; kept at 0 unless that helps by more than 2 %).
    # The nominal model's become each entry's nuis0.
    def fit_nuisance(self, model=(), start=None) -> list:
        out = []
        for k, e in enumerate(self.entries):
            P = e.sim.period
            n_ticks = min(e.sim.n_ticks, int(PHASE_WINDOW / TICK))
            rows = np.flatnonzero((e.sim.sample_tick < n_ticks) & (e.log.time >= WARMUP))
            nu0 = Nuisance(np.zeros(self.channels, dtype=int)) if start is None else start[k]
            if len(rows) < 10 or P <= 1:
                out.append(nu0)
                continue
            s0 = nu0.supply0
            rules = (False, True) if e.log.continuous is not None and e.log.continuous.any() else (False,)
            fits = [self._fit_phase(k, model, n_ticks, s0, interp) for interp in rules]
            best, cur, interp, cost = min(fits, key=lambda f: float(np.sum(f[1][self.active])))
            out.append(Nuisance(best, self._fit_supply0(lambda p0: float(np.sum(cost(best, p0)[self.active]))), interp))
        return out

    # Soft-PWM phase per channel for one duty rebuild rule: grid, then 1-tick refinement. Returns
    # (phase, cost per channel, rule, cost function).
    def _fit_phase(self, k: int, model, n_ticks: int, s0: float, interp: bool):
        e = self.entries[k]
        P = e.sim.period

        def cost(phase, supply0=None):
            sig = self.simulate(k, model, n_ticks, Nuisance(np.asarray(phase, dtype=int),
                                                             s0 if supply0 is None else supply0, interp))
            use = e.log.time[sig["rows"]] >= WARMUP
            r = e.log.pressure[sig["rows"][use]] - sig["pressure"][use]
            return np.nanmean(r * r, axis=0)

        step = max(1, P // 10)
        grid = list(range(0, P, step))
        costs = np.array([cost(np.full(self.channels, g)) for g in grid])
        best = np.array(grid)[np.argmin(costs, axis=0)]
        cur = cost(best)
        for d in [x for x in range(-step + 1, step) if x != 0]:
            trial = (best + d) % P
            c2 = cost(trial)
            better = c2 < cur
            best = np.where(better, trial, best)
            cur = np.where(better, c2, cur)
        return best, cur, interp, cost

    # Initial supply pressure (Pa gauge) minimising cost(p0): 0 unless a grid + Brent search does 2 % better.
    def _fit_supply0(self, cost) -> float:
        from scipy.optimize import minimize_scalar
        grid = np.linspace(0.0, self.config.pump.max_pressure, SUPPLY_GRID)
        costs = [cost(g) for g in grid]
        j = int(np.argmin(costs))
        if j == 0:
            return 0.0
        res = minimize_scalar(cost, bounds=(grid[j - 1], grid[min(j + 1, len(grid) - 1)]), method="bounded",
                              options={"xatol": 2e3, "maxiter": 8})
        return float(res.x) if res.fun < 0.98 * costs[0] else 0.0

    # Model-error terms of each entry from the nominal replay: a discretisation correction (Richardson:
    # twice the change from halving the sub-step), the variance of the frame-timing uncertainty (each
    # command change is known only to within a row interval: uniform, variance row^2 / 12) and, for rows
    # in closed-loop modes, the square of the difference between the held and interpolated duty rebuilds plus
    # the square of half the difference between the replays with the lower and with the higher neighbouring
    # row latched at every period start (what the log cannot tell; large where the duty dithers across a
    # min-pulse rounding step, e.g. a PID holding near full duty: on-time period - min_pulse or the whole period).
    def model_error(self) -> None:
        for k, e in enumerate(self.entries):
            e.corr = None
            sim = e.sim
            interp = bool(e.nuis0.interpolate)
            sim.set_shift(0, interp)
            sim.set_phase(e.nuis0.phase)
            sim.supply0 = e.nuis0.supply0
            h = sim.substep
            base, fine = sim.run(), sim.run(substep=h / 2.0)
            e.corr = {s: 2.0 * (fine[s] - base[s]) for s in ("reading", "angle", "supply")}
            sim.set_shift(SHIFT_TICKS, interp)
            late = sim.run()
            sim.set_shift(-SHIFT_TICKS, interp)
            early = sim.run()
            alt = lo = hi = None
            if e.log.continuous is not None and e.log.continuous.any():
                sim.set_shift(0, not interp)
                alt = sim.run()
                sim.set_shift(0, interp, -1)
                lo = sim.run()
                sim.set_shift(0, interp, 1)
                hi = sim.run()
            sim.set_shift(0, interp)
            idx = sim.sample_tick
            m = self.period_rows[k]
            row_ticks = (1.0 / e.log.rate) / TICK
            var = {}
            for s, key in (("pressure", "reading"), ("angle", "angle"), ("supply", "supply")):
                sens = (late[key] - early[key]) / (2.0 * SHIFT_TICKS)
                sens = sens[idx] if sens.ndim == 2 else sens[idx][:, None]
                corr = e.corr[key][idx] if e.corr[key].ndim == 2 else e.corr[key][idx][:, None]
                timing = uniform_filter1d(sens, m, axis=0, mode="nearest") ** 2 * row_ticks ** 2 / 12.0
                disc = uniform_filter1d(CORRECTION_DOUBT * corr, m, axis=0, mode="nearest") ** 2
                var[s] = timing + disc
                if alt is not None:
                    # PID / trajectory duty changes every tick but is logged every few: the period starts
                    # latch values the log does not hold; the other rebuild rule measures how much it matters
                    for d in (alt[key][idx] - base[key][idx], 0.5 * (hi[key][idx] - lo[key][idx])):
                        var[s] = var[s] + uniform_filter1d(d if d.ndim == 2 else d[:, None], m, axis=0,
                                                           mode="nearest") ** 2
            e.var = var
        self._cache.clear()

    # Per-row scale (signal units) of the residual of entry k: noise floor and model uncertainty combined.
    def scale(self, k: int, s: str, rows) -> np.ndarray:
        e = self.entries[k]
        v = e.var[s][rows] if e.var is not None else 0.0
        return np.sqrt(self.floor[s] ** 2 + v)

    # Noise-and-quantisation floor (signal units) of the period-averaged comparison, from the data.
    def noise_floor(self) -> dict:
        sig_p, sig_a, sig_s = [], [], []
        lsb = 1.0 / (1024.0 * self.entries[0].log.setting("sensor_slope"))
        m = self.period_rows[0]
        for e in self.entries:
            lg = e.log
            rest = _rest_rows(lg)
            for c in range(lg.channels):
                r = rest[:, c] & (lg.time >= WARMUP) & np.isfinite(lg.pressure[:, c])
                if r.sum() >= 50:
                    x = lg.pressure[r, c]
                    sig_p.append(np.std(x - np.median(x)))
                    if lg.angle is not None and np.isfinite(lg.angle[r, c]).sum() >= 50:
                        sig_a.append(np.nanstd(lg.angle[r, c]))
                else:
                    sig_p.append(_mad_noise(lg.pressure[:, c]))
                    if lg.angle is not None:
                        sig_a.append(_mad_noise(lg.angle[:, c]))
            if lg.supply is not None:
                sig_s.append(_mad_noise(lg.supply))
        sp = float(np.median(sig_p)) if sig_p else lsb
        floor = {"pressure": float(np.sqrt(sp * sp / m + lsb * lsb / 12.0))}
        sa = float(np.median(sig_a)) if sig_a else np.radians(0.5)
        # the angle can be no better than the pressure it follows: add the pressure floor through dtheta/dp
        pl = self.entries[0].sim.plant
        slope = float(np.median(np.diff(pl.T[0][:8])) / pl.P[0, 12 + 7])
        floor["angle"] = float(max(np.sqrt(sa * sa / m + (slope * floor["pressure"]) ** 2), np.radians(0.1)))
        ss = float(np.median(sig_s)) if sig_s else sp
        floor["supply"] = float(np.sqrt(ss * ss / m + lsb * lsb / 12.0))
        self.noise = {"pressure_rms": sp, "angle_rms": sa, "supply_rms": ss, "lsb": lsb}
        return floor


# Quasi-static angle (rad) per channel at pressures p (rows, n_ch) from the plant's angle tables.
def quasi_static_angle(plant, p) -> np.ndarray:
    from ..plant import layout as L
    out = np.empty_like(p)
    for c in range(p.shape[1]):
        dp = plant.P[c, L.TABLE_DP]
        out[:, c] = np.sign(p[:, c]) * np.interp(np.abs(p[:, c]), np.arange(L.TABLE_N) * dp, plant.T[c])
    return out


# Rows within JUMP_WINDOW after a duty jump to or from 0 or 1: the log cannot say within a frame when the
# valve switched; later rows carry that as the frame-timing variance, these first ones are too non-linear.
def _jump_rows(lg: LogData) -> np.ndarray:
    d = lg.duty
    jump = np.zeros(len(d), dtype=bool)
    jump[1:] = np.any((np.abs(np.diff(d, axis=0)) > 0.3) & ((d[1:] <= 0) | (d[1:] >= 1) | (d[:-1] <= 0) |
                                                             (d[:-1] >= 1)), axis=1)
    n = max(1, int(JUMP_WINDOW * lg.rate))
    hits = np.convolve(jump.astype(float), np.ones(n), mode="full")[:len(d)]
    return hits > 0


# Rows where a channel has been vented for at least 0.5 s and reads near zero (nothing but noise).
def _rest_rows(lg: LogData) -> np.ndarray:
    n = max(1, int(0.5 * lg.rate))
    off = (lg.duty <= 0.0).astype(float)
    run = uniform_filter1d(off, n, axis=0, origin=(n - 1) // 2, mode="nearest") >= 1.0 - 1e-9
    return run & (np.abs(np.nan_to_num(lg.pressure, nan=1e9)) < 3000.0)


# Rows whose signal and its whole PWM-period average (m rows centred) exist, per signal: (N, n) or (N, 1).
def _valid_rows(lg: LogData, period_ticks: int, rate: float) -> dict:
    m = max(1, int(round(rate * period_ticks * TICK)))
    out = {}
    for s, x in (("pressure", lg.pressure), ("angle", lg.angle), ("supply", lg.supply)):
        if x is None:
            continue
        fin = np.isfinite(x if x.ndim == 2 else x[:, None])
        out[s] = uniform_filter1d(fin.astype(float), m, axis=0, mode="nearest") > 1.0 - 1e-9
    return out


# Period average of a measured signal (m rows), ignoring missing values.
def _period_mean(x: np.ndarray, m: int) -> np.ndarray:
    fin = np.isfinite(x)
    tot = uniform_filter1d(np.where(fin, x, 0.0), m, axis=0, mode="nearest")
    cnt = uniform_filter1d(fin.astype(float), m, axis=0, mode="nearest")
    return np.where(cnt > 0, tot / np.maximum(cnt, 1e-12), 0.0)


# Noise estimate of a signal from its second differences (robust to slow signal content).
def _mad_noise(x: np.ndarray) -> float:
    d = np.diff(x[np.isfinite(x)], 2)
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(6.0)) if len(d) else 0.0
