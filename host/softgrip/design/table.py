"""The model beside the paper's given Tables 1, 2, 4, 5 (fit errors) and its predictions of 3 and 6."""
from __future__ import annotations

import numpy as np

from ..plant.geometry import initial_design
from ..plant.mechanics import DEFAULT_CALIBRATION
from .paper_tables import GIVEN, PRESSURE, WITHHELD
from .sweep import sweep, to_si


def given_comparison(law=None, cal=DEFAULT_CALIBRATION) -> list[tuple]:
    """Rows (param, table, value, paper deg, model deg, error deg) for every given table (values in the paper's units,
    mm for lengths).
    """
    rows = []
    for param, (table, _unit, values, paper) in GIVEN.items():
        _, model = sweep(param, [to_si(param, v) for v in values], PRESSURE, initial_design(), law, cal)
        for v, a_paper, a_model in zip(values, paper, model):
            rows.append((param, table, v, a_paper, float(a_model), float(a_model - a_paper)))
    return rows


def mean_absolute_error(law=None, cal=DEFAULT_CALIBRATION) -> float:
    """Mean absolute error (deg) of the model on the given tables."""
    return float(np.mean([abs(r[5]) for r in given_comparison(law, cal)]))


def withheld_predictions(law=None, cal=DEFAULT_CALIBRATION) -> dict:
    """Model predictions (deg) for the withheld sweeps: {param: (table, values, angles)}."""
    out = {}
    for param, (table, _unit, values) in WITHHELD.items():
        _, model = sweep(param, [to_si(param, v) for v in values], PRESSURE, initial_design(), law, cal)
        out[param] = (table, values, [float(a) for a in model])
    return out
