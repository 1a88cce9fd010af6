"""The paper's small-strain chain: E = 0.67441 MPa, nu = 0.48 -> G = 0.22784 MPa -> C10 = 0.11392 MPa, D1 = 0."""
import numpy as np

from softgrip.material import paper_silicone
from softgrip.material.modulus import small_strain, youngs_to_neo_hookean

from material_helpers import run_json, write_csv


def test_paper_numbers():
    g, c10 = youngs_to_neo_hookean(0.67441e6, 0.48)
    assert round(g / 1e6, 5) == 0.22784
    assert round(c10 / 1e6, 5) == 0.11392
    assert paper_silicone().c10 == c10


def test_small_strain_tangent_of_a_neo_hookean_is_3g():
    # a clean incompressible Neo-Hookean: the initial tangent is E = 3 G = 6 C10; the quadratic over 0-10 %
    # reads it 0.7 % low (the curve's cubic term), where a straight chord would read ~8 % low
    strain = np.linspace(0, 0.3, 301)
    stress = paper_silicone().uniaxial(1 + strain)
    s = small_strain(strain, stress)
    assert -0.01 < s.youngs / (6 * paper_silicone().c10) - 1 < 0
    assert s.strain_range == (0.0, 0.1)


def test_cli_prints_the_chain_for_a_paper_material(tmp_path, capsys):
    # a linear material with E = 0.67441 MPa given as stress and strain: the CLI reproduces the paper's numbers
    strain = np.linspace(0, 0.5, 101)
    path = write_csv(tmp_path / "linear.csv", "strain [-],stress [MPa]", zip(strain, 0.67441 * strain))
    report = run_json(capsys, path)
    s = report["small_strain"]
    assert abs(s["youngs_Pa"] - 0.67441e6) < 1.0
    assert round(s["shear_Pa"] / 1e6, 5) == 0.22784 and round(s["c10_Pa"] / 1e6, 5) == 0.11392 and s["d1"] == 0
    assert s["law"] == {"model": "neo-hookean", "c10": s["c10_Pa"]}
