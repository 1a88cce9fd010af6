"""`softgrip rig new` writes a commented plant config for a lab's parts; `softgrip rig check` validates one."""
import pytest

from softgrip.cli import main
from softgrip.plant import Plant, PlantConfig


def test_new_writes_a_commented_config_that_loads_and_runs(tmp_path, capsys):
    path = tmp_path / "itv.toml"
    rc = main(["rig", "new", str(path), "--channels", "2", "--supply", "regulated", "--set-pressure", "0.5MPa",
               "--flow-limit", "60L/min", "--droop", "10kPa@60L/min", "--response-time", "100ms", "--valve", "2/2",
               "--tube-length", "500mm,1.2m", "--tube-id", "4mm", "--sensor", "mpx5500", "--supply-sensor",
               "--chamber-law", "energy"])
    assert rc == 0
    text = path.read_text()
    assert "# Pa gauge" in text and "[exhaust_valve]" in text and "MPX5500" in text
    cfg = PlantConfig.load(path)
    assert cfg.supply.kind == "regulated" and cfg.supply.set_pressure == pytest.approx(5e5)
    assert cfg.supply.flow_limit == pytest.approx(1e-3) and cfg.supply.droop == pytest.approx(1e7)
    assert cfg.tube.length == [0.5, 1.2] and cfg.tube.inner_diameter == pytest.approx(4e-3)
    assert cfg.sensor.gain == pytest.approx(1.8e-6) and cfg.chamber.law == "energy" and cfg.valve.kind == "2/2"
    Plant(cfg).step(1e-3, [True, False], 0.0, [False, False])
    assert main(["rig", "check", str(path)]) == 0 and "ok" in capsys.readouterr().out


def test_new_pump_rig_defaults_match_the_default_plant(tmp_path):
    path = tmp_path / "pump.toml"
    assert main(["rig", "new", str(path), "--pump-spinup", "40ms"]) == 0
    cfg = PlantConfig.load(path)
    d = PlantConfig()
    assert cfg.pump.free_flow == pytest.approx(d.pump.free_flow) and cfg.pump.spinup_time == pytest.approx(0.04)
    assert cfg.valve.conductance == pytest.approx(d.valve.conductance) and cfg.supply.kind == "pump"


@pytest.mark.parametrize("text,message", [
    ("[tube]\nlength = 500\n", "tube.length = 500 is outside 0..20 m"),
    ("[tube]\nbogus = 1\n", "unknown key(s) in [tube]: bogus"),
    ("[valve]\ndelay_on = \"4 ms\"\n", "valve.delay_on must be a number"),
    ("[supply]\nkind = \"compressor\"\n", "supply.kind must be"),
    ("channels = 2\n[tube]\nlength = [0.5, 0.5, 0.5]\n", "3 values for 2 channels"),
    ("[pump\n", "not valid TOML"),
])
def test_check_reports_one_line_and_fails(tmp_path, capsys, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["rig", "check", str(path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and err[0].startswith("softgrip: error:")


def test_bad_options_and_missing_file_are_one_line_errors(tmp_path, capsys):
    assert main(["rig", "check", str(tmp_path / "none.toml")]) != 0
    assert main(["rig", "new", str(tmp_path / "x.toml"), "--flow-limit", "60 furlongs"]) != 0
    assert main(["rig", "new", str(tmp_path / "x.toml"), "--tube-length", "1m,2m"]) != 0   # 2 values, 4 channels
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(e.startswith("softgrip: error:") for e in err)
    assert not (tmp_path / "x.toml").exists()
