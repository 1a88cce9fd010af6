"""The seed paper's FEA sweeps (Abaqus, 0.07 MPa, about the initial design of section 2.1) as data.

Tables 3 (airbag width a) and 6 (spacing x) are withheld from the shared copy: only their stated
trends are kept here; the model predicts their values."""
from __future__ import annotations

PRESSURE = 0.07e6          # Pa, the paper's analysis pressure
BASELINE_ANGLE = 210.3     # deg, the initial design at 0.07 MPa

# param -> (table number, unit label, values in the paper's units, angles in deg)
GIVEN = {
    "W": (1, "mm", [14, 16, 18, 20, 22], [258.5, 210.3, 175.8, 155.3, 138.5]),
    "b": (2, "mm", [6, 8, 10, 12, 14], [110.1, 165.3, 210.3, 252.5, 289.6]),
    "n": (4, "", [11, 12, 13, 14, 15], [171.4, 190.0, 210.3, 223.6, 240.1]),
    "H": (5, "mm", [6, 7, 8, 9, 10], [87.7, 124.8, 161.9, 184.9, 210.3]),
}

# Held-out sweeps: table number, unit, the values the paper used, and the trend it states.
WITHHELD = {
    "a": (3, "mm", [2, 2.5, 3, 3.5, 4]),
    "x": (6, "mm", [9, 10, 11, 12, 13]),
}

# Sign of d(angle)/d(param) that the paper states for each of the six sweeps.
TRENDS = {"W": -1, "b": +1, "a": +1, "n": +1, "H": +1, "x": -1}
