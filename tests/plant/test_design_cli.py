"""`softgrip design ...` through the real console entry point (subprocess): outputs and exit codes."""
import json
import subprocess
import sys

import pytest


def sg(*args):
    return subprocess.run([sys.executable, "-m", "softgrip", *args], capture_output=True, text=True)


def test_table_prints_mae_within_bound():
    r = sg("design", "table", "--json")
    assert r.returncode == 0
    assert json.loads(r.stdout)["mean_absolute_error_deg"] <= 5.0


def test_sweep_json_and_plot(tmp_path):
    png = tmp_path / "x.png"
    r = sg("design", "sweep", "x", "9", "10", "11", "12", "13", "--json", "--plot", str(png))
    assert r.returncode == 0
    pts = json.loads(r.stdout)["points"]
    assert [p["value"] for p in pts] == [9, 10, 11, 12, 13] and png.stat().st_size > 1000


def test_predict_final():
    r = sg("design", "predict", "--pressure", "0.1MPa", "--mass", "300g", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["holds"] is True


@pytest.mark.parametrize("args", [("design", "sweep", "q", "1"), ("design", "sweep", "W", "14", "--pressure", "7zz"),
                                  ("design", "predict", "--W", "5"), ("design", "sweep", "n", "2.5"),
                                  ("design", "predict", "--pressure", "-5kPa")])
def test_bad_input_is_one_line_exit_2(args):
    r = sg(*args)
    assert r.returncode == 2
    assert r.stderr.startswith("softgrip: error:") and len(r.stderr.strip().splitlines()) == 1


def test_predict_at_half_a_megapascal_is_bounded_by_self_contact():
    r = sg("design", "predict", "--pressure", "0.5MPa", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["bounded_by_contact"] is True
    assert 0 < out["contact_pressure_Pa"] < 0.5e6
    assert out["angle_deg"] < 360.0
    text = sg("design", "predict", "--pressure", "0.5MPa").stdout
    assert "bounded by self-contact" in text
