"""The shipped example: reproducible from its seed, and the fit recovers the generating Yeoh law."""

from softgrip.material.analysis import analyse
from softgrip.material.example import EXAMPLE_LAW, EXAMPLE_PATH, SLACK_MM, header, write
from softgrip.material.tensile import read_tensile

from material_helpers import example_csv, run, run_json

TRUTH = {"c10": EXAMPLE_LAW.c10, "c20": EXAMPLE_LAW.c20, "c30": EXAMPLE_LAW.c30}


def test_shipped_file_regenerates_byte_for_byte(tmp_path):
    assert write(tmp_path / "again.csv").read_bytes() == EXAMPLE_PATH.read_bytes()
    text = EXAMPLE_PATH.read_text()
    assert text.startswith(header()) and "law: yeoh, c10 = 110000.0 Pa" in text and "SYNTHETIC" in text


def test_fit_recovers_generating_parameters_within_reported_uncertainty(capsys):
    report = run_json(capsys, EXAMPLE_PATH)
    assert report["recommended"]["fit"] == "yeoh"
    yeoh = next(f for f in report["fits"] if f["fit"] == "yeoh")
    for name, truth in TRUTH.items():
        p = yeoh["parameters"][name]
        assert abs(p["value"] - truth) <= p["ci95"], (name, p, truth)
        assert p["ci95"] < 0.02 * abs(truth)            # and the uncertainty is tight enough to mean something
    # slack and fracture found and trimmed; the fit's zero of strain lands on the generating 1 mm of slack
    assert report["points"]["slack_trimmed"] > 5 and report["points"]["fracture_trimmed"] == 10
    zero_mm = (report["zero_strain_in_file"] - yeoh["zero_shift"]["strain"]) * 25.0
    assert abs(zero_mm - SLACK_MM) <= 1.96 * yeoh["zero_shift"]["stderr"] * 25.0
    assert abs(report["fracture"]["strain"] - 2.9) < 0.01
    # the small-strain chain: E of an incompressible Yeoh is 6 C10
    s = report["small_strain"]
    assert abs(s["youngs_Pa"] - 6 * EXAMPLE_LAW.c10) <= s["youngs_ci95_Pa"]
    # stiffening the Neo-Hookean cannot follow: it is rejected or stays within 5 % over only part of the curve
    nh = next(f for f in report["fits"] if f["fit"] == "neo-hookean")
    assert not nh["within_5pct"]["whole_range"] and yeoh["within_5pct"]["whole_range"]


def test_text_report_names_chain_trims_and_choice(capsys):
    code, out, err = run(capsys, EXAMPLE_PATH)
    assert code == 0 and err == ""
    for text in ("G   = E / (2 (1 + 0.48))", "C10 = G / 2", "D1 = 0", "slack trimmed", "fracture trimmed",
                 "recommended: yeoh", "lowest BIC"):
        assert text in out


def test_reported_uncertainty_covers_truth_across_seeds(tmp_path):
    # coverage of the 95 % intervals over fresh noise: about 95 % of (seed, parameter) pairs must hold the truth
    hits = total = 0
    for seed in range(100, 112):
        a = analyse(read_tensile(example_csv(tmp_path / f"s{seed}.csv", seed)), "yeoh")
        fit = a.fits[0]
        for name, value, err in zip(fit.names, fit.values, fit.stderr):
            hits += abs(value - TRUTH[name]) <= 1.96 * err
            total += 1
    assert hits / total >= 0.8, f"{hits}/{total}"
