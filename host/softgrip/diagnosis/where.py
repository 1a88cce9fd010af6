"""Where the residual lies: by signal, channel, regime, pressure band, frequency band and time window,
with bias, lag, hysteresis loop area, whiteness and input correlation, and the subsystem they point to."""
from __future__ import annotations

import numpy as np

from .dataset import SIGNALS, Dataset

UNITS = {"pressure": ("kPa", 1e-3), "angle": ("deg", 180.0 / np.pi), "supply": ("kPa", 1e-3)}


def regimes(duty: np.ndarray, p: np.ndarray, rate: float) -> np.ndarray:
    """Regime label per row of one channel from duty (0..1), pressure p (Pa gauge) and row rate (Hz): inflating (rising
    faster than 20 kPa/s), holding, venting, rest (below 2 kPa).
    """
    dp = np.gradient(p) * rate
    lab = np.full(len(p), "holding", dtype=object)
    lab[(duty > 0) & (dp > 20e3)] = "inflating"
    lab[(duty < 1e-9) & (p > 2e3)] = "venting"
    lab[(duty < 1e-9) & (p <= 2e3)] = "rest"
    return lab


def breakdown(ds: Dataset, model, phases=None) -> dict:
    """Breakdown of the residual of a model over all rows (fitting and held-out) of every log."""
    acc: dict = {}
    for k, e in enumerate(ds.entries):
        cmp = ds.compare(k, model, phase=None if phases is None else phases[k])
        rows = cmp["rows"]
        use = (e.fit | e.hold)[rows]
        for s in SIGNALS:
            if s not in cmp:
                continue
            meas, sim = cmp[s]
            for c in range(meas.shape[1]):
                if s != "supply" and not ds.active[c]:
                    continue
                key = s if s == "supply" else f"{s} ch{c + 1}"
                a = acc.setdefault(key, {"signal": s, "r": [], "meas": [], "sim": [], "duty": [], "pump": [],
                                         "t": [], "p": [], "via_p": []})
                ch = 0 if s == "supply" else c
                u = use & e.valid[s][rows, c]
                if "pressure" in cmp and s == "angle":
                    u = u & e.valid["pressure"][rows, c]
                a["r"].append((meas[:, c] - sim[:, c])[u])
                a["meas"].append(meas[u, c])
                a["sim"].append(sim[u, c])
                a["duty"].append(e.log.duty[rows, ch][u])
                a["pump"].append(e.log.pump[rows][u])
                a["t"].append(e.log.time[rows][u])
                p = cmp["pressure"][0][:, ch] if "pressure" in cmp else meas[:, c]
                a["p"].append(p[u])
                if s == "angle" and "pressure" in cmp:
                    # the angle residual the pressure residual would cause through the model's dtheta/dp
                    pm, ps = cmp["pressure"][0][:, c], cmp["pressure"][1][:, c]
                    a["via_p"].append((angle_slope(ds, c, ps) * (pm - ps))[u])
    total = sum(float(np.sum(np.concatenate(a["r"]) ** 2 / ds.floor[a["signal"]] ** 2)) for a in acc.values())
    rate = ds.entries[0].log.rate
    out = {"signals": {}, "total_energy_floor_units": total}
    for key, a in acc.items():
        v = {n: np.concatenate(a[n]) for n in ("r", "meas", "sim", "duty", "pump", "t", "p")}
        out["signals"][key] = _stats(v, a["signal"], ds.floor[a["signal"]], rate, total)
        if a["via_p"]:
            via = np.concatenate(a["via_p"])
            e_r = float(np.sum(v["r"] ** 2))
            out["signals"][key]["explained_by_pressure"] = \
                float(1.0 - np.sum((v["r"] - via) ** 2) / e_r) if e_r > 0 else 0.0
    out["pointer"] = pointer(out)
    return out


def _stats(v, signal, floor, rate, total) -> dict:
    unit, scale = UNITS[signal]
    r = v["r"]
    energy = float(np.sum(r * r) / floor ** 2)
    res = {"signal": signal, "unit": unit, "rms": float(np.sqrt(np.mean(r * r))) * scale, "bias": float(np.mean(r)) * scale,
           "floor": floor * scale, "share": energy / total if total > 0 else 0.0}
    lab = regimes(v["duty"], v["p"], rate)
    res["regimes"] = {}
    for name in ("inflating", "holding", "venting", "rest"):
        m = lab == name
        if m.any():
            res["regimes"][name] = {"share": float(np.sum(r[m] ** 2) / max(np.sum(r * r), 1e-30)),
                                    "rms": float(np.sqrt(np.mean(r[m] ** 2))) * scale,
                                    "bias": float(np.mean(r[m])) * scale, "fraction_of_time": float(m.mean())}
    dsim = np.abs(np.gradient(v["sim"])) * rate
    thr = np.percentile(dsim, 75) if len(dsim) else 0
    tr = dsim > max(thr, 1e-12)
    res["transient_share"] = float(np.sum(r[tr] ** 2) / max(np.sum(r * r), 1e-30))
    edges = np.percentile(v["p"], [0, 25, 50, 75, 100])
    res["pressure_bands"] = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (v["p"] >= lo) & (v["p"] <= hi)
        res["pressure_bands"].append({"from_kPa": float(lo) / 1e3, "to_kPa": float(hi) / 1e3,
                                      "share": float(np.sum(r[m] ** 2) / max(np.sum(r * r), 1e-30))})
    spec = np.abs(np.fft.rfft(r - r.mean())) ** 2
    f = np.fft.rfftfreq(len(r), 1.0 / rate)
    res["frequency_bands"] = {}
    for name, lo, hi in (("<0.1 Hz", 0, 0.1), ("0.1-1 Hz", 0.1, 1), ("1-5 Hz", 1, 5), (">5 Hz", 5, np.inf)):
        m = (f >= lo) & (f < hi)
        res["frequency_bands"][name] = float(spec[m].sum() / max(spec.sum(), 1e-30))
    w = np.array_split(np.arange(len(r)), 8)
    res["time_windows"] = [{"t0": float(v["t"][i[0]]), "rms": float(np.sqrt(np.mean(r[i] ** 2))) * scale}
                           for i in w if len(i)]
    res["lag_s"] = _lag(v["meas"], v["sim"], rate)
    dp = np.gradient(v["p"])
    res["loop_area"] = float(-np.sum(r * dp) / max(np.sum(np.abs(dp)), 1e-30)) * scale
    res["whiteness"] = _whiteness(r, int(max(1, rate * 0.05)))
    res["input_correlation"] = {}
    for name, x in (("duty", v["duty"]), ("pump", v["pump"]), ("pressure", v["p"]), ("pressure rate", dp)):
        res["input_correlation"][name] = float(np.corrcoef(r, x)[0, 1]) if np.std(x) > 0 and np.std(r) > 0 else 0.0
    res["gap_ratio"] = res["rms"] / res["floor"] if res["floor"] > 0 else 0.0
    return res


def angle_slope(ds: Dataset, c: int, p) -> np.ndarray:
    """Model slope dtheta/dp (rad/Pa) of channel c at gauge pressures p (Pa), from the plant's quasi-static angle table.
    """
    from ..plant import layout as L
    pl = ds.entries[0].sim.plant
    dp = pl.P[c, L.TABLE_DP]
    slope = np.gradient(pl.T[c], dp)
    return np.interp(np.abs(np.asarray(p)), np.arange(len(slope)) * dp, slope)


# Lag (s) of the measured signal behind the simulated one at the cross-correlation peak of their rates.
def _lag(meas, sim, rate, max_lag=0.3) -> float:
    a, b = np.diff(meas), np.diff(sim)
    if np.std(a) == 0 or np.std(b) == 0:
        return 0.0
    n = int(max_lag * rate)
    lags = np.arange(-n, n + 1)
    cc = [np.dot(a[max(0, l):len(a) + min(0, l)], b[max(0, -l):len(b) - max(0, l)]) for l in lags]
    return float(lags[int(np.argmax(cc))] / rate)


# Residual autocorrelation at one lag (1 = fully correlated, 0 = white at that lag).
def _whiteness(r, lag) -> float:
    r = r - r.mean()
    if len(r) <= lag or np.dot(r, r) == 0:
        return 0.0
    return float(np.dot(r[:-lag], r[lag:]) / np.dot(r, r))


def pointer(b: dict) -> list:
    """The subsystem the breakdown points to, with the reasons (heuristic reading of the statistics)."""
    out = []
    for key, s in b["signals"].items():
        if s["gap_ratio"] < 1.5:
            continue
        why, sub = [], None
        rg = s["regimes"]
        ic = s["input_correlation"]
        ch = key.split(" ")[-1]
        via = s.get("explained_by_pressure", 0.0)
        if s["signal"] == "angle" and via > 0.5:
            # a wrong modelled pressure (pneumatics or its sensor) moves the modelled angle with it
            src = next((w for w in out if w["signal"] == f"pressure {ch}"), None)
            sub = src["subsystem"] if src else "sensor or pneumatics"
            why = [f"{via:.0%} of it follows the pressure residual through the model's dtheta/dp "
                   f"(see pressure {ch})"]
        elif abs(s["bias"]) > 0.6 * s["rms"]:
            ang = b["signals"].get(f"angle {ch}") if s["signal"] == "pressure" else None
            if ang is not None and ang["gap_ratio"] >= 1.5 and ang.get("explained_by_pressure", 0.0) > 0.5:
                # the measured angle sees the same pressure difference: it is real, not the sensor's
                sub, why = "pneumatics (valve, tubing, chamber or pump)", [
                    f"mostly a bias ({s['bias']:.3g} {s['unit']}) that the measured angle confirms"]
            else:
                sub, why = "sensor", [f"mostly a bias ({s['bias']:.3g} {s['unit']})"
                                      + ("; the measured angle does not see it" if ang is not None else "")]
        elif abs(ic.get("pump", 0)) > 0.5:
            sub, why = "pump / sensor supply", [f"follows the pump state (r = {ic['pump']:.2f})"]
        elif abs(s["lag_s"]) >= 0.01:
            sub, why = "sensor or tubing", [f"measured lags the model by {s['lag_s'] * 1e3:.0f} ms"]
        elif s["signal"] == "angle" and abs(s["loop_area"]) > 0.3 * s["rms"]:
            sub, why = "finger mechanics", ["residual loops against pressure (hysteresis)"]
        elif s["transient_share"] > 0.6:
            sub, why = "valve or tubing", [f"{s['transient_share']:.0%} of it in transients"]
        elif rg.get("holding", {}).get("share", 0) > 0.5:
            sub, why = "chamber (leak) or valve flow", ["mostly in steady holds"]
        elif s["signal"] == "angle":
            sub, why = "finger mechanics", ["angle differs at steady pressure"]
        else:
            sub, why = "pneumatics", ["spread over regimes"]
        out.append({"signal": key, "subsystem": sub, "why": why})
    return out
