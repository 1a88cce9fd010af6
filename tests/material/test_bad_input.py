"""Every bad input gives exit code 2 and one line 'softgrip: error: ...' naming what and where."""
import numpy as np
import pytest

from material_helpers import clean_curve, run, write_csv

HEADER = "displacement_mm,force_N"


# Writes displacement/force rows with the standard header.
def curve_file(tmp_path, d, f, header=HEADER, name="bad.csv"):
    return write_csv(tmp_path / name, header, zip(d, f))


# Asserts the CLI refused the file with one line containing every fragment.
def refused(capsys, path, *fragments, extra=()):
    code, out, err = run(capsys, path, *extra)
    assert code == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("softgrip: error: "), err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def test_unknown_columns(tmp_path, capsys):
    d, f = clean_curve()
    refused(capsys, curve_file(tmp_path, d, f, header="alpha_N,beta_mm"), "unknown columns", "'alpha_N' (unknown)")


def test_missing_units(tmp_path, capsys):
    d, f = clean_curve()
    refused(capsys, curve_file(tmp_path, d, f, header="displacement,force"), "'displacement' has no unit", "--unit")


def test_missing_unit_can_be_given_as_option(tmp_path, capsys):
    d, f = clean_curve()
    code, out, err = run(capsys, curve_file(tmp_path, d, f, header="Ext,Load"), "--column", "displacement=Ext",
                         "--column", "force=Load", "--unit", "displacement=mm", "--unit", "force=N")
    assert code == 0, err


def test_unknown_unit(tmp_path, capsys):
    d, f = clean_curve()
    refused(capsys, curve_file(tmp_path, d, f, header="displacement [furlong],force [N]"), "unknown displacement unit 'furlong'")


def test_not_a_number(tmp_path, capsys):
    path = tmp_path / "nan.csv"
    path.write_text(HEADER + "\n" + "\n".join(f"{i},{i * 0.01}" for i in range(30)) + "\n31,abc\n")
    refused(capsys, path, "line 32", "not a number ('abc')")


def test_no_such_file(tmp_path, capsys):
    refused(capsys, tmp_path / "missing.csv", "no such file")


def test_too_few_points(tmp_path, capsys):
    d, f = clean_curve(n=12)
    refused(capsys, curve_file(tmp_path, d, f), "too few points (12)")


def test_non_monotonic_displacement(tmp_path, capsys):
    d, f = clean_curve()
    d = np.concatenate([d, d[::-1][1:60]])        # an unloading branch
    f = np.concatenate([f, f[::-1][1:60]])
    refused(capsys, curve_file(tmp_path, d, f), "line 202", "non-monotonic strain", "unloading")


def test_slip_in_the_middle(tmp_path, capsys):
    d, f = clean_curve()
    f[100:110] *= 0.8                              # the grips slip and the force recovers
    refused(capsys, curve_file(tmp_path, d, f), "line 102", "stress falls 19.5 %", "grip slip")


def test_gradual_fall_after_peak_is_not_a_clean_break(tmp_path, capsys):
    d, f = clean_curve()
    tail = f[-1] * np.linspace(1, 0.05, 40)[1:]   # tearing over 20 % strain
    d2 = d[-1] + (d[1] - d[0]) * np.arange(1, 40)
    refused(capsys, curve_file(tmp_path, np.append(d, d2), np.append(f, tail)), "falls gradually", "tearing")


def test_fall_after_peak_without_break(tmp_path, capsys):
    d, f = clean_curve()
    d2 = d[-1] + (d[1] - d[0]) * np.arange(1, 20)
    refused(capsys, curve_file(tmp_path, np.append(d, d2), np.append(f, f[-1] * np.linspace(0.99, 0.8, 19))),
            "non-monotonic data", "without breaking")


def test_noisy_data(tmp_path, capsys):
    d, f = clean_curve()
    f = f + np.random.default_rng(1).normal(0, 0.1 * f.max(), f.size)
    refused(capsys, curve_file(tmp_path, d, f), "noisy data", "limit 5 %")


def test_no_linear_start_when_record_misses_the_start(tmp_path, capsys):
    d, f = clean_curve()
    refused(capsys, curve_file(tmp_path, d[40:], f[40:]), "no linear start", "misses the start")


def test_no_linear_start_when_curve_rises_quadratically(tmp_path, capsys):
    strain = np.linspace(0, 1, 200)
    refused(capsys, curve_file(tmp_path, strain * 25, 5 * strain ** 2), "no linear start")


def test_no_linear_start_when_sampled_too_sparsely(tmp_path, capsys):
    d, f = clean_curve(n=40, strain_max=3.0)
    refused(capsys, curve_file(tmp_path, d, f), "no linear start", "points")


def test_negative_forces(tmp_path, capsys):
    d, f = clean_curve()
    refused(capsys, curve_file(tmp_path, d, -f), "negative force", "negate")


def test_negative_spike(tmp_path, capsys):
    d, f = clean_curve()
    f[50] = -0.5
    refused(capsys, curve_file(tmp_path, d, f), "line 52", "negative force -0.5 N")


@pytest.mark.parametrize("extra, fragment", [
    (("--thickness", "0"), "thickness must be positive"),
    (("--width", "5 furlong"), "unknown length unit"),
    (("--column", "force"), "expected QTY=VALUE"),
    (("--unit", "mass=kg"), "quantity must be one of"),
    (("--column", "force=Nope"), "no such column"),
])
def test_bad_options(tmp_path, capsys, extra, fragment):
    d, f = clean_curve()
    refused(capsys, curve_file(tmp_path, d, f), fragment, extra=extra)
