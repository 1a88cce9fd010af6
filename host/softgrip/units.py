"""Unit parsing at the edges: everything inside softgrip is SI (Pa, s, m, kg, N)."""
from __future__ import annotations

import re

from .errors import SoftgripError

PRESSURE = {"pa": 1.0, "kpa": 1e3, "mpa": 1e6, "bar": 1e5, "mbar": 100.0, "psi": 6894.757293168}
LENGTH = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6}
TIME = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "min": 60.0}
MASS = {"kg": 1.0, "g": 1e-3}
FORCE = {"n": 1.0, "mn": 1e-3, "kn": 1e3}
FREQUENCY = {"hz": 1.0, "khz": 1e3}

_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Zµ]*)\s*$")


def parse_quantity(text: str | float, table: dict[str, float], default_unit: str | None, what: str) -> float:
    """Parses text such as "50kPa", "0.5 MPa", "7psi" (or a bare number, read in default_unit) into SI using table,
    whose factors convert each unit to SI.
    """
    if isinstance(text, (int, float)):
        return float(text) * table[default_unit.lower()] if default_unit else float(text)
    m = _NUMBER.match(str(text))
    if not m:
        raise SoftgripError(f"cannot read {what} {text!r}: expected a number with a unit, e.g. 50kPa")
    value, unit = float(m.group(1)), m.group(2).lower().replace("µ", "u")
    if not unit:
        if default_unit is None:
            raise SoftgripError(f"{what} {text!r} needs a unit ({', '.join(table)})")
        unit = default_unit.lower()
    if unit not in table:
        raise SoftgripError(f"unknown {what} unit {m.group(2)!r} in {text!r}; use one of: {', '.join(table)}")
    return value * table[unit]


def parse_pressure(text: str | float, default_unit: str | None = "kPa") -> float:
    """Pressure in Pa from text such as "50kPa", "0.1MPa", "2bar", "7psi"; a bare number is read in default_unit."""
    return parse_quantity(text, PRESSURE, default_unit, "pressure")


def parse_length(text: str | float, default_unit: str | None = "mm") -> float:
    """Length in m from text such as "16mm"; a bare number is read in default_unit."""
    return parse_quantity(text, LENGTH, default_unit, "length")


def parse_duration(text: str | float, default_unit: str | None = "s") -> float:
    """Duration in s from text such as "250ms"; a bare number is read in default_unit."""
    return parse_quantity(text, TIME, default_unit, "duration")


def parse_mass(text: str | float, default_unit: str | None = "g") -> float:
    """Mass in kg from text such as "300g"; a bare number is read in default_unit."""
    return parse_quantity(text, MASS, default_unit, "mass")
