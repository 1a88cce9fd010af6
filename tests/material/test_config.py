"""The chosen material goes into the plant's TOML config ([material] in law_to_dict form) and the plant runs with it."""
import tomllib

import numpy as np
import pytest

from softgrip.errors import SoftgripError
from softgrip.material import MooneyRivlin, NeoHookean, Ogden, Yeoh, law_from_dict, law_to_dict
from softgrip.material.config import write_material
from softgrip.material.example import EXAMPLE_PATH
from softgrip.plant import Plant, PlantConfig

from material_helpers import run, run_json


@pytest.mark.parametrize("law", [NeoHookean(113920.6), MooneyRivlin(90e3, 20e3), Yeoh(110e3, -3e3, 200.0),
                                 Ogden((232e3, 122.0), (1.5, 8.0))])
def test_round_trip_every_law(tmp_path, law):
    path = tmp_path / "m.toml"
    assert write_material(path, law, ["a comment"]) == law
    assert law_from_dict(tomllib.loads(path.read_text())["material"]) == law


def test_law_from_dict_rejects_bad_parameters():
    with pytest.raises(ValueError, match="unknown c99"):
        law_from_dict({"model": "yeoh", "c10": 1.0, "c20": 0.0, "c30": 0.0, "c99": 1.0})
    with pytest.raises(ValueError, match="missing c01"):
        law_from_dict({"model": "mooney-rivlin", "c10": 1.0})
    with pytest.raises(ValueError, match="same non-zero length"):
        law_from_dict({"model": "ogden", "mu": [1.0], "alpha": [1.0, 2.0]})


def test_replaces_material_in_an_existing_config_and_keeps_the_rest(tmp_path):
    path = tmp_path / "rig.toml"
    cfg = PlantConfig()
    cfg.channels = 2
    cfg.dump(path)
    write_material(path, Yeoh(110e3, -3e3, 200.0), ["fitted"])
    back = PlantConfig.load(path)
    assert back.channels == 2 and back.law() == Yeoh(110e3, -3e3, 200.0)
    assert path.read_text().count("[material]") == 1


def test_refuses_to_update_a_broken_toml(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[material\nmodel = 1\n")
    with pytest.raises(SoftgripError, match="not a readable TOML"):
        write_material(path, NeoHookean(1e5))


# Bending angle (rad) of channel 1 after `seconds` of pumping with its valve open.
def _angle(cfg, seconds=1.5, dt=1e-3):
    plant = Plant(cfg)
    valves = [True] + [False] * (cfg.channels - 1)
    for _ in range(int(seconds / dt)):
        out = plant.step(dt, valves, 1.0)
    return float(out.angle[0]), float(out.pressure[0])


def test_plant_runs_with_the_fitted_material(tmp_path, capsys):
    path = tmp_path / "rig.toml"
    report = run_json(capsys, EXAMPLE_PATH, "--write-config", path)
    cfg = PlantConfig.load(path)
    assert law_to_dict(cfg.law()) == report["recommended"]["law"] and cfg.material["model"] == "yeoh"
    angle, pressure = _angle(cfg)
    assert np.isfinite(angle) and angle > 0.05 and pressure > 1e3
    # same rig with the paper's Neo-Hookean: the material is what the plant's bending depends on
    paper_angle, _ = _angle(PlantConfig())
    assert paper_angle != angle


def test_cli_reports_where_it_wrote(tmp_path, capsys):
    path = tmp_path / "new.toml"
    code, out, err = run(capsys, EXAMPLE_PATH, "--model", "neo-hookean", "--write-config", path)
    assert code == 0 and f"[material] (neo-hookean) written to {path}" in out
    assert tomllib.loads(path.read_text())["material"]["model"] == "neo-hookean"
