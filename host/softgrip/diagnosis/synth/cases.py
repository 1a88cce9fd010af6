"""Validation cases: hidden effects drawn at random, written as fitting and held-out logs in the
softgrip log format. The label is kept apart from the logs (the diagnosis never sees it)."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...logs import columns
from ...material.laws import Yeoh, law_from_dict, law_to_dict
from ...plant import PlantConfig
from ...protocol import SETTINGS as FIRMWARE_SETTINGS
from ...plant.config import RHO_ANR, TubeConfig
from ...plant.plant import angle_table
from .experiments import experiment
from .truth import TruthPlant

IN_LIBRARY = ("sensor_offset_gain", "supply_sag", "sensor_lag", "valve_timing", "valve_flow", "tube", "leak",
              "pump", "polytropic", "creep", "hysteresis", "stiffening", "payload")
OUT_OF_LIBRARY = ("valve_thermal_drift", "sensor_crosstalk", "exhaust_check_valve")
MECHANICS = ("creep", "hysteresis", "stiffening", "payload")
# The firmware settings a synthetic log's sidecar records (the firmware's defaults, from the schema's table).
SETTINGS = {name: FIRMWARE_SETTINGS[name].default for name in ("pwm_hz", "min_pulse", "filter_tau", "sensor_zero",
                                                               "sensor_slope")}


@dataclass
class Case:
    """One synthetic validation case: its label, the hidden effects and their truth parameters, channel count, recorded
    signals, seed, sensor noise (V rms), global truth parameters and material override.
    """
    label: str                               # "none", an IN_LIBRARY name, "a+b", or an OUT_OF_LIBRARY name
    effects: list                            # [(name, channel index or None, {truth params})]
    channels: int
    angles: bool
    supply: bool
    seed: int
    noise_v: float
    glob: dict = field(default_factory=dict)
    material: dict | None = None

    @property
    def kind(self) -> str:
        """The case's kind: "none", "single", "two" (a+b) or "out" (an effect outside the library)."""
        if self.label == "none":
            return "none"
        if "+" in self.label:
            return "two"
        return "out" if self.label in OUT_OF_LIBRARY else "single"


def draw_effect(name: str, rng: np.random.Generator, cfg: PlantConfig):
    """Truth parameters of one hidden effect (channel params, global params, material override), in the truth kernel's
    units (SI units or fractions).
    """
    u = rng.uniform
    sgn = rng.choice([-1.0, 1.0])
    if name == "sensor_offset_gain":
        return {"dv": sgn * u(0.02, 0.07), "gain": 1.0 + rng.choice([-1, 1]) * u(0.05, 0.12)}, {}, None
    if name == "supply_sag":
        return {}, {"sag_pump": u(0.03, 0.08), "sag_coil": u(0.0, 0.003), "sag_tau": u(0.02, 0.1)}, None
    if name == "sensor_lag":
        return {"lag1": u(0.015, 0.04), "lag2": u(0.01, 0.03)}, {}, None
    if name == "valve_timing":
        return {"coil_tau": u(0.004, 0.009), "coil_on": u(0.6, 0.8), "coil_off": u(0.1, 0.25)}, {}, None
    if name == "valve_flow":
        which = rng.integers(3)
        d = {}
        if which in (0, 2):
            d.update(csup_f=u(0.4, 0.65), bsup=u(0.28, 0.42))
        if which in (1, 2):
            d.update(cexh_f=u(0.4, 0.65))
        return d, {}, None
    if name == "tube":
        length, dia, nseg = u(1.5, 3.5), cfg.tube.inner_diameter, 6
        seg = TubeConfig(length=length / nseg, inner_diameter=dia, friction_factor=cfg.tube.friction_factor)
        return {"tube_n": nseg, "tube_vol": math.pi / 4 * dia ** 2 * length, "tube_c": seg.conductance}, {}, None
    if name == "leak":
        c_eq, pu = u(1.0, 4.0) * 1e-10, cfg.p_atm + 1e5
        return {"leak_k": c_eq * RHO_ANR * pu / (pu * pu - cfg.p_atm ** 2)}, {}, None
    if name == "pump":
        return {}, {"pump_f": u(0.4, 0.7), "pump_alpha": rng.choice([u(0.4, 0.7), u(1.5, 2.5)]),
                    "pump_pmax_f": u(0.6, 1.0)}, None
    if name == "polytropic":
        return {"therm_tau": u(0.5, 5.0)}, {}, None
    if name == "creep":
        g = u(0.1, 0.3) * rng.dirichlet([1, 1, 1])
        return {"cg1": g[0], "cg2": g[1], "cg3": g[2], "ct1": 0.5, "ct2": 5.0, "ct3": 40.0}, {}, None
    if name == "hysteresis":
        return {"hyst_z": u(0.03, 0.1)}, {}, None
    if name == "stiffening":
        law = law_from_dict(cfg.material)
        c10 = law.shear_modulus / 2.0
        return {}, {}, law_to_dict(Yeoh(c10, c10 * u(0.05, 0.15), c10 * u(0.0, 0.01)))
    if name == "payload":
        return {"payload_a": u(0.1, 0.3), "payload_m": u(0.0, 1.5)}, {}, None
    if name == "valve_thermal_drift":
        return {"drift_k": u(0.3, 0.5), "drift_tau": u(10.0, 30.0)}, {}, None
    if name == "sensor_crosstalk":
        return {"xtalk": u(0.08, 0.2)}, {}, None
    if name == "exhaust_check_valve":
        return {"crack": u(4e3, 12e3)}, {}, None
    raise ValueError(f"unknown truth effect {name!r}")


def draw_case(label: str, seed: int, cfg: PlantConfig | None = None) -> Case:
    """Draws a case for label ("none", an effect name, or "a+b") from seed."""
    cfg = cfg or PlantConfig()
    rng = np.random.default_rng(seed)
    names = [] if label == "none" else label.split("+")
    channels = 2 if "sensor_crosstalk" in names else int(rng.integers(1, 3))
    angles = bool(any(n in MECHANICS for n in names) or rng.random() < 0.5)
    supply = bool(rng.random() < 0.3)
    case = Case(label, [], channels, angles, supply, seed, float(rng.uniform(0.002, 0.004)))
    for name in names:
        ch_params, glob, material = draw_effect(name, rng, cfg)
        ch = 1 if name == "sensor_crosstalk" else int(rng.integers(channels))
        case.effects.append((name, ch if ch_params else None, ch_params))
        case.glob.update(glob)
        if material:
            case.material = material
    return case


def write_log(case: Case, path: Path, seconds: float, exp_seed: int, cfg: PlantConfig | None = None) -> Path:
    """Runs the truth plant for one experiment of `seconds` s and writes NAME.csv + NAME.csv.json; returns the path."""
    cfg = PlantConfig.from_dict((cfg or PlantConfig()).to_dict())
    cfg.channels = case.channels
    rng = np.random.default_rng(exp_seed)
    channel = [{"phase": int(rng.integers(50))} for _ in range(case.channels)]
    for name, ch, params in case.effects:
        if ch is not None:
            channel[ch].update(params)
    tables = None
    if case.material:
        c2 = PlantConfig.from_dict(cfg.to_dict())
        c2.material = case.material
        tables = np.tile(angle_table(c2), (case.channels, 1))
    truth = TruthPlant(cfg, channel, case.glob, tables)
    duty, pump = experiment(rng, seconds, case.channels)
    r = truth.run(duty, pump, SETTINGS, rng, noise_v=case.noise_v, supply_fitted=case.supply)
    n = case.channels
    angle = None
    if case.angles:
        angle = np.degrees(r["angle"] + rng.normal(0.0, np.radians(0.3), r["angle"].shape))
    rows = len(r["time"])
    flags = (r["pump"] > 0.5).astype(int) | 2 | (4 if case.supply else 0)
    cols = columns(n, angles=case.angles)
    data = [r["time"] + 1.0, np.arange(rows) % 65536]
    for c in range(n):
        data += [r["pressure"][:, c], np.zeros(rows), r["duty"][:, c], np.ones(rows), np.zeros(rows)]
    data += [np.zeros(rows), flags, (r["pump"] > 0.5).astype(int), r["supply"]]
    if case.angles:
        data += [angle[:, c] for c in range(n)]
    data.append(np.zeros(rows))
    arr = np.column_stack(data)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        np.savetxt(f, arr, fmt="%.9g", delimiter=",")
    meta = {"format": "softgrip-log", "format_version": 1, "channels": n, "rows": rows, "gaps": 0,
            "telemetry_rate_Hz": 200, "settings": dict(SETTINGS, supply_fitted=1.0 if case.supply else 0.0),
            "experiment": {"name": "synthetic validation log", "description": "softgrip.diagnosis.synth"},
            "rig": "synthetic truth plant (softgrip.diagnosis.synth); hidden effects withheld"}
    Path(str(path) + ".json").write_text(json.dumps(meta, indent=2) + "\n")
    return path


def write_case(case: Case, folder, fit_seconds: float = 40.0, hold_seconds: float = 30.0,
               cfg: PlantConfig | None = None) -> tuple[Path, Path]:
    """Writes a case's fitting and held-out logs (fit_seconds, hold_seconds in s) into folder; returns (fit path, held-
    out path).
    """
    folder = Path(folder)
    fit = write_log(case, folder / "fit.csv", fit_seconds, case.seed * 7 + 1, cfg)
    hold = write_log(case, folder / "holdout.csv", hold_seconds, case.seed * 7 + 2, cfg)
    return fit, hold


def write_folder(case: Case, folder, fit_seconds: float = 40.0, hold_seconds: float = 30.0,
                 cfg: PlantConfig | None = None) -> dict:
    """Writes a case in the layout of the blind validation generator (docs/diagnosis.md, "Validation"): fit_1.csv,
    held_1.csv (+ sidecars), model.toml (the nominal rig) and answer.json; returns the answer dict with "folder".
    """
    folder = Path(folder)
    cfg = cfg or PlantConfig()
    write_log(case, folder / "fit_1.csv", fit_seconds, case.seed * 7 + 1, cfg)
    write_log(case, folder / "held_1.csv", hold_seconds, case.seed * 7 + 2, cfg)
    cfg.dump(folder / "model.toml")
    answer = {"label": case.label, "kind": case.kind,
              "effects": [{"name": name, "channel": ch, "params": {k: float(v) for k, v in params.items()}}
                          for name, ch, params in case.effects]}
    (folder / "answer.json").write_text(json.dumps(answer, indent=2) + "\n")
    return dict(answer, folder=str(folder))
