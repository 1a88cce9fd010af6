"""Blind validation cases: per case a drawn nominal rig (model.toml), hidden effects (answer.json only), and 2-4
logs in the softgrip log format (fit_*.csv, held_*.csv with sidecars) simulated by the blind truth kernel."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from . import effects as fx
from . import excitation, sim
from .rigs import Rig, draw_rig, model_toml

PREROLL = 1.0            # s of VENT simulated before a log starts recording
TELEMETRY_DIV = 5        # 200 Hz telemetry from the 1 kHz tick
DEFAULT_CASES = 40
CASE_SHARE = (("none", 0.2), ("two", 0.175), ("out", 0.175))


def case_kinds(seed: int, n_cases: int) -> list[str]:
    """The kind of each case: ~20 % none, ~17.5 % two, ~17.5 % out of library, the rest single; shuffled by seed."""
    if n_cases < 4:
        return ["single", "none", "two", "out"][:n_cases]
    kinds = []
    for kind, share in CASE_SHARE:
        kinds += [kind] * max(1, int(round(share * n_cases)))
    kinds += ["single"] * (n_cases - len(kinds))
    rng = np.random.default_rng([seed, 0xB11D])
    rng.shuffle(kinds)
    return kinds


def _draw_channels(rng) -> int:
    return int(rng.choice([1, 2, 3, 4], p=[0.2, 0.3, 0.15, 0.35]))


def _draw_kind(rng) -> str:
    return str(rng.choice(["pump", "regulated", "hold"], p=[0.5, 0.2, 0.3]))


def _effects_for(kind: str, slot: int, seed: int, rng) -> list[str]:
    """Effect names of a case; `slot` counts the cases of this kind before it (singles and out-of-library
    cases cycle through their lists in a seeded order, so 14 singles cover every in-library effect)."""
    if kind == "none":
        return []
    if kind == "single":
        order = list(fx.IN_LIBRARY)
        np.random.default_rng([seed, 0x51]).shuffle(order)
        return [order[slot % len(order)]]
    if kind == "out":
        order = list(fx.OUT_OF_LIBRARY)
        np.random.default_rng([seed, 0x0D]).shuffle(order)
        return [order[slot % len(order)]]
    while True:
        a, b = (str(x) for x in rng.choice(fx.IN_LIBRARY, size=2, replace=False))
        if fx.GROUP[a] != fx.GROUP[b]:
            return [a, b]


def _rig_for(names: list[str], rng) -> Rig:
    while True:
        kind, nch = _draw_kind(rng), _draw_channels(rng)
        if "pump" in names or "pump_brownout" in names:
            kind = str(rng.choice(["pump", "hold"]))
        rig = draw_rig(rng, kind, nch)
        if all(fx.applicable(n, rig) for n in names):
            break
    if any(n in fx.FINGER_EFFECTS for n in names):
        rig.angles = True
    # the lab's logging tool: one log format (and one duty convention) for all its logs
    rig.notes["format_version"] = 2 if rig.glob["exhaust_valves"] or rng.random() < 0.7 else 1
    rig.notes["latched"] = rig.notes["format_version"] >= 2 and rng.random() < 0.25
    _tune_gains(rig, rng)
    return rig


# A lab tunes its PID to the rig: lower gains on stiff supplies and on 2/2 pairs, faster PWM on regulated 3/2 rigs.
def _tune_gains(rig: Rig, rng) -> None:
    g = rig.glob
    if g["supply_kind"] == 1 and not g["exhaust_valves"]:
        hz = float(rng.choice([40.0, 50.0]))
        rig.settings["pwm_hz"] = hz
        g["period_ticks"] = int(round(1000 / hz))
        for i, ch in enumerate(rig.chans):
            ch["phase"] = (rig.nch - 1 - i) * (g["period_ticks"] // rig.nch)
    scale = 1.0
    if g["supply_kind"] == 1:
        scale = 0.3
    if g["exhaust_valves"]:
        scale = min(scale, 0.4)
    if scale < 1.0:
        for i, ch in enumerate(rig.chans):
            ch["kp"] = round(ch["kp"] * scale, 9)
            ch["ki"] = round(ch["ki"] * scale, 9)
            rig.settings["kp"][i] = ch["kp"]
            rig.settings["ki"][i] = ch["ki"]


def _sidecar(rig: Rig, version: int, duty_logged: str, rows: int, gaps: int, name: str, kind: str,
             duration: float) -> dict:
    meta = {
        "format": "softgrip-log", "format_version": version, "channels": rig.nch,
        "started": "2026-12-17T09:00:00+0000", "finished": "2026-12-17T09:00:%02d+0000" % min(59, int(duration)),
        "rows": rows, "gaps": gaps, "telemetry_rate_Hz": 200, "port": "blindtruth",
        "firmware": {"protocol_version": 1, "firmware_version": "0.1.0", "channels": rig.nch, "baud": 250000},
        "settings": rig.settings,
        "experiment": {"name": name, "description": f"{kind} excitation, {duration:.1f} s"},
        "rig": rig.text, "interrupted": False, "device_gaps": 0, "host_frame_errors": 0,
    }
    if version >= 2:
        meta["duty_logged"] = duty_logged
    return meta


def _write_log(path: Path, rig: Rig, out, gout, rng, kind: str, duration: float) -> dict:
    nch = rig.nch
    pre = int(PREROLL * 1000)
    phase = int(rng.integers(0, TELEMETRY_DIV))
    ticks = np.arange(pre + phase, out.shape[0], TELEMETRY_DIV)
    hold = bool(rig.glob["exhaust_valves"])
    version, latched = rig.notes["format_version"], rig.notes["latched"]
    keep = np.ones(len(ticks), bool)
    if rng.random() < 0.2:
        for _ in range(int(rng.integers(1, 4))):
            keep[int(rng.integers(10, len(ticks) - 10))] = False
    counter0 = int(rng.integers(0, 65536))
    counter = (counter0 + np.arange(len(ticks))) % 65536
    gap = np.zeros(len(ticks), int)
    lost = 0
    for i in range(len(ticks)):
        if not keep[i]:
            lost += 1
        elif lost:
            gap[i] = lost
            lost = 0
    t_board = float(rng.uniform(3.0, 600.0))
    time_s = np.round(t_board + (ticks - pre) * 1e-3 + rng.uniform(0.1e-3, 0.4e-3, len(ticks)), 6)
    cols, data = ["time_s", "counter"], [time_s, counter]
    o = out[ticks]
    for c in range(nch):
        cols += [f"ch{c + 1}_pressure_Pa", f"ch{c + 1}_setpoint_Pa", f"ch{c + 1}_duty"]
        data += [o[:, c, 0], o[:, c, 1], o[:, c, 3] if latched else o[:, c, 2]]
        if hold and version >= 2:
            cols.append(f"ch{c + 1}_exhaust_duty")
            data.append(o[:, c, 5] if latched else o[:, c, 4])
        cols += [f"ch{c + 1}_mode", f"ch{c + 1}_faults"]
        data += [o[:, c, 6], np.zeros(len(ticks))]
    pump = gout[ticks, 0]
    flags = pump.astype(int) | 2 | (4 if rig.glob["supply_fitted"] else 0)
    cols += ["faults", "flags", "pump", "supply_Pa"]
    data += [np.zeros(len(ticks)), flags, pump, gout[ticks, 1]]
    if rig.angles:
        for c in range(nch):
            ang = np.degrees(o[:, c, 7]) + rng.normal(0, 0.3, len(ticks))
            if rng.random() < 0.3:
                for _ in range(int(rng.integers(1, 4))):
                    a = int(rng.integers(0, len(ticks)))
                    ang[a:a + int(rng.integers(20, 100))] = np.nan
            cols.append(f"ch{c + 1}_angle_deg")
            data.append(ang)
    if rng.random() < 0.1:          # a lab's logger adds its own receive time (a column the format does not name)
        cols.append("host_time_s")
        data.append(np.round(time_s + 0.004 + rng.exponential(0.002, len(ticks)), 6))
    cols.append("gap")
    data.append(gap)
    table = np.column_stack(data)[keep]
    if rng.random() < 0.05:         # the logger lost the pressure for a while, with every valve venting
        _blank_pressure(table, cols, o[keep][:, :, 6], rng)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        np.savetxt(f, table, fmt="%.9g", delimiter=",")
    meta = _sidecar(rig, version, "latched" if latched else "commanded", int(keep.sum()), int(gap.sum()),
                    path.stem, kind, duration)
    Path(str(path) + ".json").write_text(json.dumps(meta, indent=1) + "\n")
    return {"file": path.name, "excitation": kind, "duration_s": round(duration, 3), "format_version": version,
            "duty_logged": meta.get("duty_logged", "commanded"), "rows": int(keep.sum())}


def _blank_pressure(table, cols, modes, rng) -> None:
    vent = np.all(modes == 0, axis=1)
    runs, start = [], None
    for i, v in enumerate(np.append(vent, False)):
        if v and start is None:
            start = i
        elif not v and start is not None:
            if i - start >= 150:
                runs.append((start, i))
            start = None
    if not runs:
        return
    a, b = runs[int(rng.integers(0, len(runs)))]
    n = min(b - a - 20, int(rng.integers(100, 200)))
    idx = [j for j, c in enumerate(cols) if c.endswith("_pressure_Pa")]
    table[a + 10:a + 10 + n, idx] = np.nan


def simulate(rig: Rig, sched: excitation.Schedule, seed: int, battery_v: float | None = None):
    """Runs the kernel over one schedule; returns (per-tick channel outputs, per-tick global outputs)."""
    glob = dict(rig.glob, seed=seed, t0=0.0)
    if battery_v is not None:
        glob["v_batt"] = battery_v
    return sim.run(glob, rig.chans, sched.mode, sched.val)


def visibility(base, alt, angles: bool) -> dict:
    """How plainly an effect shows in an open-loop probe: the 98th percentile over time and channels of
    |effect - nominal twin| in the 20 ms mean of the pressure (kPa) and in the angle (degree), and the largest
    raw pressure difference (kPa)."""
    pre = int(PREROLL * 1000)
    k = np.ones(20) / 20
    a, b = alt[pre:, :, 0], base[pre:, :, 0]
    smooth = np.stack([np.convolve(a[:, c] - b[:, c], k, mode="valid") for c in range(a.shape[1])], axis=1)
    out = {"pressure_kPa": round(float(np.percentile(np.abs(smooth), 98)) / 1e3, 2),
           "spike_kPa": round(float(np.abs(a - b).max()) / 1e3, 2)}
    if angles:
        out["angle_deg"] = round(float(np.degrees(np.percentile(np.abs(alt[pre:, :, 7] - base[pre:, :, 7]), 98))), 2)
    return out


def visible(sig: dict, name: str) -> bool:
    """Whether a careful engineer would see the effect in the data (thresholds of the blind truth)."""
    if sig["pressure_kPa"] >= 3.0 or sig.get("angle_deg", 0.0) >= 3.0:
        return True
    return name == "sensor_emi" and sig["spike_kPa"] >= 8.0


def _plan_logs(rig: Rig, rng) -> list[tuple[str, str, float]]:
    n_fit = int(rng.choice([1, 2]))
    n_held = int(rng.choice([1, 2])) if n_fit == 2 else int(rng.choice([1, 1, 2]))
    fit_pool = [k for k in excitation.FIT_KINDS if rig.nch > 1 or k != "mixed_steps"]
    held_pool = [k for k in excitation.HELD_KINDS if not rig.glob["exhaust_valves"] or k != "duty_ramp"]
    fit_kinds = [str(k) for k in rng.permutation(fit_pool)]
    plan = []
    for j in range(n_fit):
        plan.append(("fit", fit_kinds[j % len(fit_kinds)], float(rng.uniform(12.0, 30.0))))
    for j in range(n_held):
        used = {k for _, k, _ in plan}
        choices = [k for k in held_pool if k not in used] or held_pool
        plan.append(("held", str(rng.choice(choices)), float(rng.uniform(6.0, 20.0))))
    return plan


def make_case(seed: int, idx: int, kind: str, folder: Path, names: list[str] | None = None, slot: int = 0) -> dict:
    """Draws, simulates and writes one case; returns its answer dict (with "folder"). Each hidden effect is
    redrawn (up to 3 times, then with a new rig) until it shows against the nominal twin in an open-loop probe
    (the valve commands a replay would send): a careful engineer would see it."""
    rng = np.random.default_rng([seed, idx, 0xCA5E])
    names = _effects_for(kind, slot, seed, rng) if names is None else list(names)
    best = None
    for attempt in range(12):
        if attempt % 3 == 0:
            nominal = _rig_for(names, rng)
            plan = _plan_logs(nominal, rng)
            scheds = [excitation.build(nominal, k, d, PREROLL, rng) for _, k, d in plan]
            noise_seeds = [int(rng.integers(1, 2 ** 62)) for _ in plan]
            probe = excitation.build(nominal, "duty_steps", 10.0, PREROLL, rng)
            base = simulate(nominal, probe, 1)[0] if names else None
        rig = nominal.copy()
        answers, shown = [], 0
        for name in names:
            alone = nominal.copy()
            state = rng.bit_generator.state
            fx.apply(name, alone, rng)
            rng.bit_generator.state = state
            answers.append(fx.apply(name, rig, rng))
            sig = visibility(base, simulate(alone, probe, 1)[0], nominal.angles)
            sig["visible"] = visible(sig, name)
            answers[-1]["signal"] = sig
            shown += sig["visible"]
        if best is None or shown > best[0]:
            best = (shown, nominal, rig, plan, scheds, noise_seeds, answers)
        if shown == len(names):
            break
    _, nominal, rig, plan, scheds, noise_seeds, answers = best
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "model.toml").write_text(model_toml(nominal.model))
    logs = []
    elapsed = 0.0
    counts = {"fit": 0, "held": 0}
    for (role, ekind, duration), sched, noise in zip(plan, scheds, noise_seeds):
        counts[role] += 1
        battery = None
        if rig.glob["batt_drain"] > 0:
            battery = max(rig.glob["batt_min"], rig.glob["v_batt"] - rig.glob["batt_drain"] * elapsed)
        out, gout = simulate(rig, sched, noise, battery)
        logs.append(_write_log(folder / f"{role}_{counts[role]}.csv", rig, out, gout, rng, ekind, duration))
        elapsed += duration + PREROLL + float(rng.uniform(5, 30))
    answer = {"label": f"s{seed}-c{idx:02d}", "kind": kind, "effects": answers, "seed": seed, "case": idx,
              "rig": rig.text, "rig_kind": rig.kind, "logs": logs}
    (folder / "answer.json").write_text(json.dumps(answer, indent=1) + "\n")
    return dict(answer, folder=str(folder))


def generate(seed: int, out_dir, n_cases: int | None = None) -> list[dict]:
    """Writes n_cases (default 40) blind cases under out_dir/case_NN and returns their answer dicts."""
    out_dir = Path(out_dir)
    n = DEFAULT_CASES if n_cases is None else int(n_cases)
    if n < 1:
        raise ValueError("n_cases must be at least 1")
    kinds = case_kinds(seed, n)
    width = max(2, int(math.log10(n)) + 1)
    return [make_case(seed, i, k, out_dir / f"case_{i:0{width}d}", slot=kinds[:i].count(k))
            for i, k in enumerate(kinds)]
