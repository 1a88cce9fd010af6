"""Logs recorded from the emulated board (real firmware core, real client, pty) with an
injected leak on channel 2; `softgrip diagnose fit.csv --holdout held.csv` must name the leak on channel 2; and
fault-free closed-loop (PID) logs must not be taken for a gap."""
import json
import subprocess
import sys

import numpy as np
import pytest

from tooling import require_tool

from softgrip.client import Device
from softgrip.emulator import Emulator
from softgrip.experiment import Experiment, Step, run_experiment


# Open-loop duty steps, one channel at a time (a shared supply hides which chamber leaks when both fill together).
def duty_steps(name: str, levels) -> Experiment:
    steps = []
    for duty, hold in levels:
        for ch in (1, 2):
            steps += [Step("duty", [ch], 0.6, duty=1.0), Step("duty", [ch], hold, duty=duty),
                      Step("vent", [ch], 1.5)]
    return Experiment(name, "duty steps for the diagnosis", 200.0, steps, {})


@pytest.fixture(scope="module")
def board_logs(tmp_path_factory):
    require_tool("g++", "g++")
    require_tool("gcc", "gcc")
    out = tmp_path_factory.mktemp("emulated")
    with Emulator(backend="native", speed="realtime", faults=["leak:2"]) as emu:
        with Device.open(emu.port, timeout=20.0) as dev:
            fit = run_experiment(dev, duty_steps("fit", [(0.9, 2.0), (0.8, 2.0)]), out / "fit.csv", progress=False)
            held = run_experiment(dev, duty_steps("held", [(0.88, 2.0), (0.93, 2.0)]), out / "held.csv", progress=False)
    return fit, held


def test_diagnose_names_the_injected_leak_on_channel_2(board_logs):
    fit, held = board_logs
    r = subprocess.run([sys.executable, "-m", "softgrip", "diagnose", str(fit), "--holdout", str(held), "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["verdict"] in ("explained", "partly explained"), d["verdict"]
    assert d["effects"][0] == "leak", d["effects"]
    prm = d["chosen"]["effects"][0]["parameters"]
    per = lambda name: np.array([np.nan if v is None else v for v in prm[name]["value"]])
    g = 2.0 * per("conductance") + per("laminar")    # both paths' flow per pascal near 100 kPa gauge
    assert np.nanargmax(g) == 1, g                    # channel 2 (index 1)
    assert g[1] > 3 * np.nan_to_num(g[0]), g


# Closed-loop pressure steps on channels 1 and 2 (the PID's duty changes every tick, the log holds every 5th).
def pid_steps(name: str, levels) -> Experiment:
    steps = []
    for p, hold in levels:
        steps += [Step("set", [1, 2], hold, pressure=p), Step("vent", [1, 2], 1.5)]
    return Experiment(name, "PID steps for the diagnosis", 200.0, steps, {})


def test_fault_free_pid_logs_show_no_significant_gap(tmp_path):
    require_tool("g++", "g++")
    require_tool("gcc", "gcc")
    # each log from a freshly booted board: the supply starts empty (the charged-supply nuisance is the leak
    # test's; this one is about the PID duty the log holds only every 5th tick)
    # setpoints the default rig holds below full duty: above ~45 kPa from an empty supply the PID dithers
    # between period - min_pulse and the whole period, which a 200 Hz log cannot replay (docs/diagnosis.md)
    logs = []
    for name, levels in (("fit", [(30e3, 3.0), (40e3, 3.0), (20e3, 3.0)]), ("held", [(25e3, 3.0), (35e3, 3.0)])):
        with Emulator(backend="native", speed="realtime") as emu:
            with Device.open(emu.port, timeout=20.0) as dev:
                logs.append(run_experiment(dev, pid_steps(name, levels), tmp_path / f"{name}.csv", progress=False))
    fit, held = logs
    r = subprocess.run([sys.executable, "-m", "softgrip", "diagnose", str(fit), "--holdout", str(held), "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["verdict"] == "no significant gap", (d["verdict"], d["baseline"], d["effects"])


# Records fault-free PID logs (fitting, held-out) on freshly booted boards of a rig; returns their paths.
def record_rig_pid_logs(tmp_path, plant_config, settings, fit_levels, held_levels):
    from softgrip.settings_file import apply_settings
    logs = []
    for name, levels in (("fit", fit_levels), ("held", held_levels)):
        with Emulator(backend="native", speed="realtime", plant_config=plant_config) as emu:
            with Device.open(emu.port, timeout=20.0) as dev:
                if settings:
                    apply_settings(dev, settings)
                logs.append(run_experiment(dev, pid_steps(name, levels), tmp_path / f"{name}.csv", progress=False))
    return logs


def diagnose_json(fit, held, model):
    r = subprocess.run([sys.executable, "-m", "softgrip", "diagnose", str(fit), "--holdout", str(held), "--model",
                        str(model), "--json", "--quiet"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_hold_pair_rig_replays_with_no_significant_gap(tmp_path):
    require_tool("g++", "g++")
    from softgrip.emulator import rigs
    from softgrip.logs import Log
    if "exhaust_duty" not in Log.__dataclass_fields__:
        pytest.skip("needs log format 2 (the ch{i}_exhaust_duty column) to replay 2/2 pairs")
    cfg = rigs.plant_config("hold-pair")
    fit, held = record_rig_pid_logs(tmp_path, cfg, rigs.settings("hold-pair"),
                                    [(40e3, 3.0), (80e3, 3.0), (60e3, 3.0)], [(50e3, 3.0), (70e3, 3.0)])
    model = tmp_path / "hold-pair.toml"
    cfg.dump(model)
    d = diagnose_json(fit, held, model)
    assert d["verdict"] == "no significant gap", (d["verdict"], d["baseline"], d["effects"])


def test_regulated_supply_rig_replays_with_no_significant_gap(tmp_path):
    require_tool("g++", "g++")
    from softgrip.plant import PlantConfig
    cfg = PlantConfig()
    if getattr(getattr(cfg, "supply", None), "kind", None) is None:
        pytest.skip("needs the plant's regulated supply ([supply] kind = \"regulated\")")
    cfg.supply.kind = "regulated"
    cfg.supply.set_pressure = 150e3
    fit, held = record_rig_pid_logs(tmp_path, cfg, None, [(30e3, 3.0), (60e3, 3.0), (45e3, 3.0)],
                                    [(40e3, 3.0), (55e3, 3.0)])
    model = tmp_path / "regulated.toml"
    cfg.dump(model)
    d = diagnose_json(fit, held, model)
    assert d["verdict"] == "no significant gap", (d["verdict"], d["baseline"], d["effects"])
