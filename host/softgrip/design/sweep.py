"""One-parameter sweeps about a base design, evaluated in one vectorised model call.

How each parameter changes the geometry (seed 2.1): W changes the sidewalls (b fixed, Eq. 15);
b keeps the sidewall thickness d (W = b + 2 d); a keeps the pitch (thinner walls, longer finger);
H keeps the finger height and the strain-limiting layer (thinner top face); n and x keep the ends
(Eq. 16: the finger length follows)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..material.laws import paper_silicone
from ..plant.geometry import MM, FingerGeometry, final_design, initial_design
from ..plant.mechanics import DEFAULT_CALIBRATION, bending_angle, geometry_arrays

PARAMS = {"W": "width", "b": "airbag_length", "a": "airbag_width", "H": "airbag_depth", "n": "n_airbags",
          "x": "pitch", "L": "length"}
LENGTH_PARAMS = {"W", "b", "a", "H", "x"}


def base_design(name: str) -> FingerGeometry:
    """The named base design: "initial" (seed section 2.1) or "final" (seed section 2.3)."""
    if name == "initial":
        return initial_design()
    if name == "final":
        return final_design()
    raise ValueError(f"unknown base design {name!r}; use initial or final")


def vary(base: FingerGeometry, param: str, value: float) -> FingerGeometry:
    """The base design with one parameter set (value in SI, m; n as an integer)."""
    if param == "W":
        return replace(base, width=value)
    if param == "b":
        return replace(base, airbag_length=value, width=value + 2.0 * base.sidewall)
    if param == "a":
        return replace(base, airbag_width=value)
    if param == "H":
        return replace(base, airbag_depth=value)
    if param == "n":
        if value != int(value) or value < 1:
            raise ValueError(f"n must be a positive whole number, got {value:g}")
        return replace(base, n_airbags=int(value))
    if param == "x":
        return replace(base, pitch=value)
    raise ValueError(f"unknown parameter {param!r}; choose one of {', '.join(p for p in PARAMS if p != 'L')}")


def angles_deg(designs, pressure: float, law=None, cal=DEFAULT_CALIBRATION) -> np.ndarray:
    """Angles (deg) of many designs at one gauge pressure (Pa), in one vectorised call (designs are checked first)."""
    for d in designs:
        d.check()
    law = law or paper_silicone()
    return np.degrees(bending_angle(geometry_arrays(designs), pressure, law, cal))


def sweep(param: str, values, pressure: float, base: FingerGeometry, law=None, cal=DEFAULT_CALIBRATION):
    """Sweep of param over values (SI, m; n as counts) about base at gauge pressure (Pa); returns (designs, angles in
    deg).
    """
    designs = [vary(base, param, float(v)) for v in values]
    return designs, angles_deg(designs, pressure, law, cal)


def to_si(param: str, value: float) -> float:
    """Converts a CLI value of param (mm for lengths) to SI (m)."""
    return value * MM if param in LENGTH_PARAMS else value
