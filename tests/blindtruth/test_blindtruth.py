"""The blind validation generator: logs that read back, reproducible by seed, physically sane, valid answer keys,
hidden effects that show in the data, and the firmware rules it is built on."""
from __future__ import annotations

import json
import tomllib
from dataclasses import fields, is_dataclass

import numpy as np
import pytest

from softgrip.blindtruth import effects as fx
from softgrip.blindtruth import excitation, generate, rigs
from softgrip.blindtruth.__main__ import main
from softgrip.blindtruth.generate import case_kinds, simulate, visibility, visible
from softgrip.logs import read_log
from softgrip.plant.config import PlantConfig

@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    out = tmp_path_factory.mktemp("blind")
    return out, generate(4242, out, n_cases=6)


def test_case_mix_has_every_kind():
    kinds = case_kinds(7, 40)
    assert len(kinds) == 40
    assert {k: kinds.count(k) for k in set(kinds)} == {"none": 8, "two": 7, "out": 7, "single": 18}


def test_cases_have_the_contract_files_and_answer_keys(cases):
    out, answers = cases
    assert len(answers) == 6
    for a in answers:
        folder = out / a["folder"].split("/")[-1]
        assert (folder / "model.toml").exists()
        assert sorted(p.name for p in folder.glob("fit_*.csv")), "no fit log"
        assert sorted(p.name for p in folder.glob("held_*.csv")), "no held-out log"
        assert 2 <= len(list(folder.glob("*.csv"))) <= 4
        for p in folder.glob("*.csv"):
            assert (folder / (p.name + ".json")).exists()
        on_disk = json.loads((folder / "answer.json").read_text())
        assert on_disk["kind"] == a["kind"] and on_disk["label"] == a["label"]
        names = [e["name"] for e in a["effects"]]
        want = {"none": 0, "single": 1, "two": 2, "out": 1}[a["kind"]]
        assert len(names) == want
        pool = fx.OUT_OF_LIBRARY if a["kind"] == "out" else fx.IN_LIBRARY
        assert all(n in pool for n in names)
        sidecars = [json.loads(q.read_text()) for q in sorted(folder.glob("*.csv.json"))]
        assert len({(m["format_version"], m.get("duty_logged")) for m in sidecars}) == 1   # one lab, one tool
        nch = sidecars[0]["channels"]
        for e in a["effects"]:
            assert e["channel"] is None or 1 <= e["channel"] <= nch
            assert e["params"]


def test_logs_read_back_and_are_sane(cases):
    out, answers = cases
    for a in answers:
        folder = out / a["folder"].split("/")[-1]
        toml = tomllib.loads((folder / "model.toml").read_text())
        for p in sorted(folder.glob("*.csv")):
            log = read_log(p)
            meta = log.meta
            assert meta["format"] == "softgrip-log" and meta["format_version"] in (1, 2)
            assert log.channels == meta["channels"] == toml["channels"]
            assert len(log) == meta["rows"] and log.frames_lost == meta["gaps"]
            assert 5.0 <= log.time[-1] - log.time[0] <= 41.0
            assert np.all(np.diff(log.time) > 0)
            assert np.all(np.isfinite(log.duty))
            blank = ~np.isfinite(log.pressure)
            if blank.any():                     # an intended blank: all channels, while every channel vents
                assert np.all(blank.all(axis=1) == blank.any(axis=1))
                assert np.all(log.mode[blank.any(axis=1)] == 0) and blank.any(axis=1).mean() < 0.1
            supply_max = toml["supply"].get("set_pressure", toml["pump"]["max_pressure"])
            assert np.nanmin(log.pressure) > -15e3
            assert np.nanmax(log.pressure) < supply_max + 30e3
            assert np.all((log.duty >= 0) & (log.duty <= 1))
            assert set(np.unique(log.mode)) <= {0.0, 1.0, 3.0, 4.0}
            settings = meta["settings"]
            for name in ("sensor_zero", "sensor_slope", "kp", "ki"):
                assert len(settings[name]) == log.channels
            header = p.read_text().split("\n", 1)[0].split(",")
            if settings["exhaust_valve"] and meta["format_version"] == 2:
                assert "ch1_exhaust_duty" in header
                exh = np.genfromtxt(p, delimiter=",", skip_header=1, usecols=header.index("ch1_exhaust_duty"))
                assert np.all((exh >= 0) & (exh <= 1))
            else:
                assert "ch1_exhaust_duty" not in header
            if log.angle is not None:
                share_blank = np.mean(~np.isfinite(log.angle))
                assert share_blank < 0.2


def test_model_toml_names_only_plantconfig_keys(cases):
    out, answers = cases
    known = {f.name: f for f in fields(PlantConfig)}
    for a in answers:
        toml = tomllib.loads((out / a["folder"].split("/")[-1] / "model.toml").read_text())
        for key, value in toml.items():
            assert key in known, key
            if isinstance(value, dict):
                sub = getattr(PlantConfig(), key)
                assert is_dataclass(sub)
                names = {f.name for f in fields(sub)}
                for k in value:
                    assert k in names, f"{key}.{k}"
        cfg = PlantConfig.from_dict(toml)       # the whole rig loads and validates
        assert cfg.channels == toml["channels"] and cfg.valve.kind == toml["valve"]["kind"]


def test_same_seed_same_bytes_other_seed_differs(tmp_path):
    a = generate(99, tmp_path / "a", n_cases=2)
    b = generate(99, tmp_path / "b", n_cases=2)
    c = generate(100, tmp_path / "c", n_cases=2)
    for x, y, z in zip(a, b, c):
        assert [e["name"] for e in x["effects"]] == [e["name"] for e in y["effects"]]
        fa = (tmp_path / "a" / x["folder"].split("/")[-1] / "fit_1.csv").read_bytes()
        fb = (tmp_path / "b" / y["folder"].split("/")[-1] / "fit_1.csv").read_bytes()
        fc = (tmp_path / "c" / z["folder"].split("/")[-1] / "fit_1.csv").read_bytes()
        assert fa == fb
        assert fa != fc


def _twin(name: str, seed: int):
    """A rig that fits the effect, the nominal run and the effected run of one schedule (same noise seed)."""
    rng = np.random.default_rng([seed, 17])
    for _ in range(50):
        kind = str(rng.choice(["pump", "regulated", "hold"]))
        rig = rigs.draw_rig(rng, kind, 2)
        if fx.applicable(name, rig):
            break
    rig.angles = True
    sched = excitation.build(rig, "duty_steps", 8.0, 1.0, rng)
    effected = rig.copy()
    answer = fx.apply(name, effected, rng)
    base, _ = simulate(rig, sched, 5)
    alt, _ = simulate(effected, sched, 5)
    return rig, answer, base, alt


@pytest.mark.parametrize("name", fx.IN_LIBRARY + fx.OUT_OF_LIBRARY)
def test_hidden_effect_changes_the_log(name):
    # on one of three drawn rigs the effect shows plainly against its nominal twin
    signals = []
    for seed in (3, 4, 5):
        rig, answer, base, alt = _twin(name, seed)
        assert answer["name"] == name
        sig = visibility(base, alt, True)
        signals.append(sig)
        if visible(sig, name):
            break
    else:
        pytest.fail(f"{name} does not show: {signals}")


def test_generated_effects_show_in_their_logs(cases):
    _, answers = cases
    for a in answers:
        for e in a["effects"]:
            assert visible(e["signal"], e["name"]), e


def test_nominal_twin_is_identical_and_noise_follows_the_seed():
    rng = np.random.default_rng(11)
    rig = rigs.draw_rig(rng, "pump", 2)
    sched = excitation.build(rig, "duty_steps", 4.0, 1.0, rng)
    a, b, c = simulate(rig, sched, 9)[0], simulate(rig.copy(), sched, 9)[0], simulate(rig, sched, 10)[0]
    assert np.array_equal(a, b)
    assert not np.array_equal(a[:, :, 0], c[:, :, 0])
    assert np.abs(a[:, :, 0] - c[:, :, 0]).mean() < 2e3       # only the sensor noise differs


def test_true_pressures_stay_between_atmosphere_and_supply():
    rng = np.random.default_rng(5)
    for kind in ("pump", "regulated", "hold"):
        rig = rigs.draw_rig(rng, kind, 3)
        sched = excitation.build(rig, "pid_steps", 8.0, 1.0, rng)
        out, gout = simulate(rig, sched, 1)
        true_p = out[:, :, 8]
        assert np.all(np.isfinite(out))
        assert true_p.min() > -2e3
        assert true_p.max() <= gout[:, 2].max() + 2e3
        if kind == "regulated":
            assert gout[:, 2].max() < rig.glob["p_set"] + 20e3


def test_soft_pwm_latches_with_the_minimum_pulse():
    rng = np.random.default_rng(2)
    rig = rigs.draw_rig(rng, "pump", 1)
    rig.glob["period_ticks"] = 50
    rig.chans[0].update(min_pulse_ticks=4, phase=0)
    sched = excitation.Schedule(3000, 1)
    for i, d in enumerate([0.02, 0.05, 0.5, 0.95, 0.99, 1.0]):
        sched.send(0.1 + 0.4 * i, 0, excitation.DUTY, d)
    out, _ = simulate(rig, sched, 1)
    latched = [out[int((0.1 + 0.4 * i) * 1000) + 120, 0, 3] for i in range(6)]
    # 1 tick -> off, 2.5 -> the 4-tick minimum, 25 ticks, 47.5 -> 46 (off pulse kept at 4), 49.5 -> full, full
    assert latched == pytest.approx([0.0, 4 / 50, 0.5, 46 / 50, 1.0, 1.0])
    commanded = [out[int((0.1 + 0.4 * i) * 1000) + 120, 0, 2] for i in range(6)]
    assert commanded == pytest.approx([0.02, 0.05, 0.5, 0.95, 0.99, 1.0])


def test_cli_writes_cases(tmp_path, capsys):
    assert main(["--seed", "5", "--out", str(tmp_path), "--cases", "1"]) == 0
    assert "1 cases" in capsys.readouterr().out
    assert (tmp_path / "case_00" / "answer.json").exists()
    with pytest.raises(SystemExit):
        main(["--seed", "5", "--out", str(tmp_path), "--cases", "0"])
    (tmp_path / "file").write_text("")
    assert main(["--seed", "5", "--out", str(tmp_path / "file"), "--cases", "1"]) == 2
    assert "cannot write cases" in capsys.readouterr().err
