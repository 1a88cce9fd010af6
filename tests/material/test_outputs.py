"""The JSON report's fields and the plot."""
import math

from softgrip.material.example import EXAMPLE_PATH

from material_helpers import run, run_json


def test_json_fields(capsys):
    r = run_json(capsys, EXAMPLE_PATH)
    for key in ("file", "source", "columns", "specimen", "points", "slack", "fracture", "noise", "small_strain",
                "fits", "recommended", "uncertainty", "resolvable_from_strain"):
        assert key in r
    assert set(r["small_strain"]) >= {"youngs_Pa", "youngs_stderr_Pa", "strain_range", "poisson", "shear_Pa", "c10_Pa", "d1"}
    assert [f["fit"] for f in r["fits"]] == ["neo-hookean", "mooney-rivlin", "yeoh", "ogden-1", "ogden-2"]
    for f in r["fits"]:
        assert set(f) >= {"parameters", "law", "rms_Pa", "rms_relative", "bic", "aic", "within_5pct", "stable",
                          "significant", "valid", "problems", "zero_shift", "shear_modulus_Pa"}
        assert all(math.isfinite(p["value"]) and p["stderr"] >= 0 for p in f["parameters"].values())
        assert f["law"]["model"] == ("ogden" if f["fit"].startswith("ogden") else f["fit"])
    assert r["recommended"]["reason"].startswith("lowest BIC")


def test_model_choice(capsys):
    assert [f["fit"] for f in run_json(capsys, EXAMPLE_PATH, "--model", "ogden")["fits"]] == ["ogden-1", "ogden-2"]
    assert [f["fit"] for f in run_json(capsys, EXAMPLE_PATH, "--model", "yeoh")["fits"]] == ["yeoh"]


def test_plot_is_written(tmp_path, capsys):
    png = tmp_path / "fit.png"
    code, out, err = run(capsys, EXAMPLE_PATH, "--plot", png)
    assert code == 0 and f"plot written to {png}" in out
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 50_000
