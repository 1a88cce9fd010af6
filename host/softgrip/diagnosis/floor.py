"""The floor a residual is measured against: sensor noise and quantisation from the data, and the model's own
error (discretisation, frame timing, closed-loop duty rebuild) from replays of the nominal model."""
from __future__ import annotations

import numpy as np
from scipy.ndimage import uniform_filter1d

from ..firmware_rules import TICK
from ..plant import layout as L
from .split import WARMUP, rest_rows

SHIFT_TICKS = 2       # ticks of the +- command shift that measures the frame-timing sensitivity
CORRECTION_DOUBT = 0.5  # share of the discretisation correction kept as model uncertainty


def model_error(ds) -> None:
    """Sets the model-error terms of each entry from the nominal replay: a discretisation correction (Richardson: twice
    the change from halving the sub-step), the variance of the frame-timing uncertainty (each command change is known
    only to within a row interval: uniform, variance row^2 / 12) and, for rows in closed-loop modes, the square of
    the difference between the held and interpolated duty rebuilds plus the square of half the difference between the
    replays with the lower and with the higher neighbouring row latched at every period start (what the log cannot
    tell; large where the duty dithers across a min-pulse rounding step, e.g. a PID holding near full duty: on-time
    period - min_pulse or the whole period).
    """
    for k, e in enumerate(ds.entries):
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
        m = ds.period_rows[k]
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
    ds.clear_cache()


def noise_floor(ds) -> tuple[dict, dict]:
    """Noise-and-quantisation floor (signal units: Pa, rad) of the period-averaged comparison, from the data."""
    sig_p, sig_a, sig_s = [], [], []
    lsb = 1.0 / (1024.0 * ds.entries[0].log.setting("sensor_slope"))
    m = ds.period_rows[0]
    for e in ds.entries:
        lg = e.log
        rest = rest_rows(lg)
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
    pl = ds.entries[0].sim.plant
    slope = float(np.median(np.diff(pl.T[0][:8])) / pl.P[0, L.TABLE_DP])
    floor["angle"] = float(max(np.sqrt(sa * sa / m + (slope * floor["pressure"]) ** 2), np.radians(0.1)))
    ss = float(np.median(sig_s)) if sig_s else sp
    floor["supply"] = float(np.sqrt(ss * ss / m + lsb * lsb / 12.0))
    noise = {"pressure_rms": sp, "angle_rms": sa, "supply_rms": ss, "lsb": lsb}
    return floor, noise



# Noise estimate of a signal from its second differences (robust to slow signal content).
def _mad_noise(x: np.ndarray) -> float:
    d = np.diff(x[np.isfinite(x)], 2)
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(6.0)) if len(d) else 0.0
