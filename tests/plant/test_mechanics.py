"""Finger mechanics: zero/monotone response, the paper's trends, the given-table error bound."""
import numpy as np
import pytest

from softgrip.design.paper_tables import PRESSURE, TRENDS, GIVEN, WITHHELD
from softgrip.design.sweep import sweep, to_si
from softgrip.design.table import given_comparison
from softgrip.material.laws import law_from_dict, paper_silicone
from softgrip.plant import final_design, initial_design
from softgrip.plant.grasp import holds
from softgrip.plant.mechanics import angle_of, blocked_force

MAE_BOUND = 5.0   # deg on Tables 1, 2, 4, 5 (model: 4.27 deg at the fitted factors)


def test_zero_pressure_zero_angle():
    assert float(angle_of(initial_design(), 0.0, paper_silicone())) == 0.0


def test_angle_rises_with_pressure_then_holds_at_self_contact_final_design_0_to_0_5_MPa():
    from softgrip.plant.mechanics import contact_pressure, geometry_arrays
    p = np.linspace(0, 0.5e6, 26)
    a = np.asarray(angle_of(final_design(), p, paper_silicone()))
    g = {k: v[0] for k, v in geometry_arrays(final_design()).items()}
    pc = float(contact_pressure(g, paper_silicone()))
    assert 0.0 < pc < 0.5e6
    free, held = p[1:] <= pc, p[:-1] >= pc
    assert np.all(np.diff(a)[free] > 0) and np.all(np.diff(a)[held] == 0.0)
    assert np.degrees(a[-1]) < 360.0


def test_baseline_is_the_papers_210_deg():
    assert abs(np.degrees(float(angle_of(initial_design(), PRESSURE, paper_silicone()))) - 210.3) < 3.0


def test_given_table_error_bound():
    errors = [abs(r[5]) for r in given_comparison()]
    assert len(errors) == 20
    assert np.mean(errors) <= MAE_BOUND


@pytest.mark.parametrize("param", sorted(TRENDS))
def test_each_sweep_has_the_papers_trend(param):
    values = (GIVEN.get(param) or WITHHELD.get(param))[2]
    _, angles = sweep(param, [to_si(param, v) for v in values], PRESSURE, initial_design())
    assert np.all(np.sign(np.diff(angles)) == TRENDS[param])


def test_every_material_law_gives_a_response():
    for d in ({"model": "mooney-rivlin", "c10": 0.09e6, "c01": 0.02e6}, {"model": "yeoh", "c10": 0.1e6, "c20": 0.01e6, "c30": 0.0},
              {"model": "ogden", "mu": [0.228e6], "alpha": [2.0]}):
        a = float(angle_of(initial_design(), PRESSURE, law_from_dict(d)))
        assert 50.0 < np.degrees(a) < 600.0


def test_blocked_force_grows_with_pressure_and_grasp_holds_300g():
    law = paper_silicone()
    f1, f2 = blocked_force(final_design(), 50e3, law), blocked_force(final_design(), 100e3, law)
    assert 0 < f1 < f2
    assert holds(final_design(), 100e3, 0.300, law, fingers=4, friction=0.8)
    assert not holds(final_design(), 5e3, 0.300, law, fingers=4, friction=0.8)


def test_bounded_angle_holds_at_contact_and_matches_below_it():
    import numpy as np
    from softgrip.material.laws import paper_silicone
    from softgrip.plant.geometry import final_design
    from softgrip.plant.mechanics import bending_angle, bounded_angle, contact_pressure, geometry_arrays, groove_gap
    law = paper_silicone()
    g = geometry_arrays(final_design())
    pc = float(contact_pressure(g, law)[0])
    p = np.array([0.5 * pc, 0.99 * pc, 1.5 * pc, 0.5e6])
    angle, bounded = bounded_angle({k: v[0] for k, v in g.items()}, p, law)
    assert list(bounded) == [False, False, True, True]
    assert angle[0] == bending_angle({k: v[0] for k, v in g.items()}, p[0], law)
    assert angle[2] == angle[3] and angle[2] >= angle[1]
    assert float(groove_gap({k: v[0] for k, v in g.items()}, 0.0, law)) == pytest.approx(final_design().groove_width)
