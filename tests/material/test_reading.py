"""Header and unit reading: force/displacement or stress/strain, units in brackets or suffixes, delimiters."""
import numpy as np
import pytest

from softgrip.material.tensile import parse_column, read_tensile

from material_helpers import clean_curve, run_json, write_csv


@pytest.mark.parametrize("text, quantity, unit", [
    ("force_N", "force", "N"), ("Force [N]", "force", "N"), ("Load (kN)", "force", "kN"),
    ("displacement_mm", "displacement", "mm"), ("Extension (mm)", "displacement", "mm"),
    ("strain [%]", "strain", "%"), ("strain_%", "strain", "%"), ("Tensile stress (MPa)", "stress", "MPa"),
    ("stress_kPa", "stress", "kPa"), ("time_s", "time", "s"), ("force", "force", None), ("temperature_C", None, "C"),
])
def test_header_cells(text, quantity, unit):
    c = parse_column(text)
    assert (c.quantity, c.unit) == (quantity, unit if quantity else c.unit)


def test_force_displacement_to_strain_and_stress(tmp_path):
    d, f = clean_curve()
    path = write_csv(tmp_path / "t.csv", "Extension (cm),Load [kN]", zip(d / 10, f / 1000))
    data = read_tensile(path, gauge_length=25e-3, width=5e-3, thickness=2e-3)
    assert np.allclose(data.strain, d / 25.0) and np.allclose(data.stress, f / 10e-6)


def test_stress_strain_percent_with_semicolons_and_decimal_commas(tmp_path):
    d, f = clean_curve()
    rows = "\n".join(f"{e:.6f};{s:.6f}".replace(".", ",") for e, s in zip(d / 25 * 100, f / 10e-6 / 1e6))
    path = tmp_path / "eu.csv"
    path.write_text("# exported\nstrain [%];stress [MPa]\n" + rows + "\n")
    data = read_tensile(path)
    assert data.source == "stress-strain"
    assert np.allclose(data.strain, d / 25, atol=1e-8) and np.allclose(data.stress, f / 10e-6, rtol=1e-5, atol=1)


def test_geometry_options_scale_the_stress(tmp_path, capsys):
    d, f = clean_curve()
    path = write_csv(tmp_path / "t.csv", "displacement_mm,force_N", zip(d, f))
    thin = run_json(capsys, path, "--thickness", "1mm", "--model", "neo-hookean")
    thick = run_json(capsys, path, "--thickness", "2", "--model", "neo-hookean")
    assert thin["specimen"]["thickness_m"] == 1e-3
    assert abs(thin["fits"][0]["law"]["c10"] / thick["fits"][0]["law"]["c10"] - 2.0) < 1e-6
