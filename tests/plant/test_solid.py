"""The finger's box description: volumes from the design parameters, and membership."""
import numpy as np
import pytest

from softgrip.plant.geometry import MM, final_design, initial_design
from softgrip.plant.solid import finger_solid


@pytest.mark.parametrize("geom", [final_design(), initial_design()])
def test_volumes_follow_the_parameters(geom):
    s = finger_solid(geom)
    g = geom
    passage_len = g.end_length + (g.n_airbags - 1) * (g.pitch - g.airbag_width)
    assert s.cavity_volume == pytest.approx(g.n_airbags * g.airbag_volume + passage_len * g.passage_area, rel=1e-12)
    block = g.length * g.width * g.height
    grooves = (g.n_airbags - 1) * g.groove_width * g.groove_depth * g.width
    assert s.silicone_volume == pytest.approx(block - grooves - s.cavity_volume, rel=1e-12)


def test_membership_and_planes():
    s = finger_solid(final_design())
    a = s.airbags[0].centre
    groove = s.grooves[0].centre
    wall = np.array([s.airbags[0].hi[0] + 1 * MM, 0.0, 8 * MM])
    assert list(s.contains([a, groove, wall])) == [False, False, True]
    assert s.planes(0)[0] == 0.0 and s.planes(0)[-1] == pytest.approx(115 * MM)


def test_groove_cutting_the_passage_is_refused():
    with pytest.raises(ValueError, match="groove depth"):
        finger_solid(final_design().with_(groove_depth=11 * MM))
