"""Diagnosis end to end on seeded synthetic logs (the truth plant's hidden effect is withheld)."""
import json
import subprocess
import sys

import numpy as np
import pytest

from tooling import require_tool

from softgrip.diagnosis import diagnose
from softgrip.diagnosis.synth.cases import draw_case, write_case
from softgrip.logs import read_log


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    require_tool("gcc", "gcc")
    out = {}
    for label, seed in (("none", 1), ("sensor_offset_gain", 3), ("leak", 5)):
        out[label] = write_case(draw_case(label, seed), tmp_path_factory.mktemp(label))
    return out


def test_logs_are_softgrip_logs(cases):
    fit, _ = cases["none"]
    log = read_log(fit)
    assert log.channels >= 1 and len(log) > 1000 and log.meta["format"] == "softgrip-log"


def test_no_effect_is_no_significant_gap(cases):
    fit, hold = cases["none"]
    d = diagnose([fit], holdout=[hold])
    assert d.verdict == "no significant gap", d.summary


def test_sensor_offset_is_named_and_shrinks(cases):
    fit, hold = cases["sensor_offset_gain"]
    d = diagnose([fit], holdout=[hold])
    assert d.effects and d.effects[0] == "sensor_offset_gain", d.summary
    assert d.chosen.hold_rms < 0.3 * d.baseline.hold_rms
    js = d.to_dict()
    assert js["schema"] == "softgrip-diagnosis/2" and js["chosen"]["effects"][0]["name"] == "sensor_offset_gain"
    json.dumps(js)


def test_cli_report_and_errors(cases, tmp_path):
    fit, hold = cases["sensor_offset_gain"]
    exe = [sys.executable, "-m", "softgrip"]
    r = subprocess.run(exe + ["diagnose", str(fit), "--holdout", str(hold), "--report", str(tmp_path / "rep"),
                              "--json"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["verdict"] in ("explained", "partly explained")
    assert (tmp_path / "rep" / "report.md").exists() and (tmp_path / "rep" / "measured_vs_simulated.png").exists()
    r = subprocess.run(exe + ["diagnose", str(tmp_path / "missing.csv")], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("softgrip: error:") and "Traceback" not in r.stderr


def test_leak_is_named_on_its_channel(cases):
    fit, hold = cases["leak"]
    case = draw_case("leak", 5)
    ch = next(c for _, c, _ in case.effects)
    d = diagnose([fit], holdout=[hold])
    assert d.effects and d.effects[0] == "leak", d.summary
    v = d.chosen.values[0]
    g = 2.0 * v["conductance"] + v["laminar"]       # both paths' flow per pascal near 100 kPa gauge
    assert int(np.argmax(g)) == ch, d.summary
    assert d.chosen.hold_rms < 0.5 * d.baseline.hold_rms


def test_model_error_terms(cases):
    from softgrip.diagnosis.dataset import Dataset
    from softgrip.diagnosis.split import rest_rows
    from softgrip.diagnosis.logdata import load
    from softgrip.plant import PlantConfig
    fit, hold = cases["none"]
    ds = Dataset([load(fit)], [load(hold)], PlantConfig())
    e = ds.entries[0]
    assert all(np.isfinite(v).all() for v in e.var.values())
    rest = rest_rows(e.log)[:, 0] & (e.log.time > 2.0)
    assert np.sqrt(np.median(e.var["pressure"][rest, 0])) < 0.1 * ds.floor["pressure"]   # nothing moves at rest
    # the Richardson correction brings the replay closer to one at an 8x finer sub-step
    h = e.sim.substep
    coarse, fine = e.sim.run()["reading"][:, 0], e.sim.run(substep=h / 8)["reading"][:, 0]
    corrected = coarse + e.corr["reading"][:, 0]
    assert np.sqrt(np.mean((corrected - fine) ** 2)) < 0.5 * np.sqrt(np.mean((coarse - fine) ** 2))
