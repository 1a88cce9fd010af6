"""Reading a tensile-test CSV: unit-bearing columns to engineering strain and nominal stress (SI).

A file holds either force and displacement (crosshead) columns, turned into strain and stress with the
specimen geometry, or stress and strain columns directly. Units come from the header ("force_N",
"Force [N]", "displacement (mm)", "strain [%]") or from the caller. Lines starting with '#' are comments.
"""
from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SoftgripError
from ..units import FORCE, LENGTH, PRESSURE

# The paper's GB/T 528-2009 type-1 dumbbell: 25 mm gauge section, 5 mm wide; 2 mm is the standard's thickness.
GAUGE_LENGTH = 25e-3
WIDTH = 5e-3
THICKNESS = 2e-3

UNITS = {
    "force": {**FORCE, "kgf": 9.80665, "gf": 9.80665e-3, "lbf": 4.4482216152605},
    "displacement": {**LENGTH, "in": 0.0254},
    "stress": {**PRESSURE, "n/mm2": 1e6, "n/mm^2": 1e6, "n/m2": 1.0, "n/m^2": 1.0},
    "strain": {"%": 1e-2, "pct": 1e-2, "percent": 1e-2, "-": 1.0, "1": 1.0, "frac": 1.0, "mm/mm": 1.0, "m/m": 1.0},
    "time": {"s": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0},
}

# Words that name each quantity in a header, e.g. "Load [kN]" is a force, "Extension (mm)" a displacement.
ALIASES = {
    "force": ("force", "load", "f", "standard_force", "tensile_force"),
    "displacement": ("displacement", "extension", "elongation", "crosshead", "position", "deformation", "disp", "dl",
                     "travel", "standard_travel", "crosshead_displacement"),
    "stress": ("stress", "sigma", "nominal_stress", "engineering_stress", "tensile_stress"),
    "strain": ("strain", "epsilon", "engineering_strain", "tensile_strain"),
    "time": ("time", "t"),
}

_BRACKETED = re.compile(r"^\s*(.*?)\s*[\[(]\s*([^\])]*?)\s*[\])]\s*$")


@dataclass
class Column:
    """A header cell recognised: its text, the quantity it holds (or None) and the unit as written (or None)."""
    header: str            # the header text as written
    quantity: str | None   # force, displacement, stress, strain, time, or None if not recognised
    unit: str | None       # unit as written (None if the header has none)


@dataclass
class TensileData:
    """One tensile loading curve in SI units, rows in file order."""
    path: str
    strain: np.ndarray       # engineering strain (dimensionless), uncorrected for slack
    stress: np.ndarray       # nominal stress, Pa
    line: np.ndarray         # the 1-based line number in the file of each row
    source: str              # "force-displacement" or "stress-strain"
    columns: dict            # quantity -> {"header", "unit"} of the columns used
    gauge_length: float      # m
    width: float             # m
    thickness: float         # m
    ignored: list = field(default_factory=list)   # header texts of columns not used

    @property
    def area(self) -> float:
        """Specimen cross-section, width x thickness, m^2."""
        return self.width * self.thickness

    def force(self) -> np.ndarray:
        """Force (N) for each row: the nominal stress (Pa) times the specimen's cross-section (m^2)."""
        return self.stress * self.area

    def displacement(self) -> np.ndarray:
        """Displacement (m) for each row: the engineering strain times the gauge length."""
        return self.strain * self.gauge_length


def split_header(text: str) -> tuple[str, str | None]:
    """Splits a header cell into its name and unit: "Force [N]" -> ("force", "N"), "force_N" -> ("force", "N")."""
    m = _BRACKETED.match(text)
    if m:
        return _normal(m.group(1)), m.group(2) or None
    name = _normal(text)
    for quantity, words in ALIASES.items():
        if name in words:
            return name, None
        for word in sorted(words, key=len, reverse=True):
            if name.startswith(word + "_") and name[len(word) + 1:]:
                unit = text.strip()[len(word) + 1:]
                return word, unit
    return name, None


# Lower-case, spaces and dashes to underscores: "Nominal Stress" -> "nominal_stress".
def _normal(text: str) -> str:
    return re.sub(r"[\s\-]+", "_", text.strip().lower())


def parse_column(text: str) -> Column:
    """Recognises a header cell as a quantity with (maybe) a unit."""
    name, unit = split_header(text)
    for quantity, words in ALIASES.items():
        if name in words:
            return Column(text.strip(), quantity, unit)
    return Column(text.strip(), None, unit)


def unit_factor(quantity: str, unit: str, header: str) -> float:
    """The factor from a unit as written to SI for a quantity; raises SoftgripError naming the column."""
    key = unit.strip().lower().replace("µ", "u").replace(" ", "")
    table = UNITS[quantity]
    if key not in table:
        raise SoftgripError(f"column {header!r}: unknown {quantity} unit {unit!r}; use one of: {', '.join(table)}")
    return table[key]


# Reads the CSV's comment-free lines: header cells, rows, their line numbers, and whether ',' is the decimal mark.
def _read_table(path: Path) -> tuple[list[str], list[list[str]], list[int], bool]:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise SoftgripError(f"no such file: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SoftgripError(f"cannot read {path}: {exc}") from None
    lines = [(i + 1, ln) for i, ln in enumerate(text.splitlines()) if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise SoftgripError(f"{path}: no header and no data (only comments or empty)")
    delimiter = next((d for d in ("\t", ";", ",") if d in lines[0][1]), ",")
    rows = list(csv.reader([ln for _, ln in lines], delimiter=delimiter))
    return rows[0], rows[1:], [n for n, _ in lines[1:]], delimiter != ","


# Picks the columns used: explicit --column choices first, then the header's recognised quantities.
def _choose(columns: list[Column], chosen: dict[str, str]) -> dict[str, int]:
    picks: dict[str, int] = {}
    headers = [c.header for c in columns]
    for quantity, name in chosen.items():
        if quantity not in ALIASES:
            raise SoftgripError(f"--column {quantity}={name}: quantity must be one of {', '.join(ALIASES)}")
        matches = [i for i, c in enumerate(columns) if c.header == name or split_header(c.header)[0] == _normal(name)]
        if not matches:
            raise SoftgripError(f"--column {quantity}={name}: no such column; the file has {', '.join(map(repr, headers))}")
        picks[quantity] = matches[0]
    for i, c in enumerate(columns):
        if c.quantity and c.quantity not in picks and i not in picks.values():
            picks[c.quantity] = i
    return picks


def read_tensile(path: str | Path, *, gauge_length: float = GAUGE_LENGTH, width: float = WIDTH,
                 thickness: float = THICKNESS, columns: dict[str, str] | None = None,
                 units: dict[str, str] | None = None) -> TensileData:
    """Reads a tensile test: returns strain and stress (Pa) with the specimen geometry used (gauge_length, width,
    thickness in m).
    """
    path = Path(path)
    for what, value in (("gauge length", gauge_length), ("width", width), ("thickness", thickness)):
        if not value > 0:
            raise SoftgripError(f"specimen {what} must be positive, got {value * 1e3:g} mm")
    header, rows, numbers, decimal_comma = _read_table(path)
    cols = [parse_column(h) for h in header]
    units = {k.lower(): v for k, v in (units or {}).items()}
    for quantity in units:
        if quantity not in UNITS:
            raise SoftgripError(f"--unit {quantity}=...: quantity must be one of {', '.join(UNITS)}")
    picks = _choose(cols, {k.lower(): v for k, v in (columns or {}).items()})
    if "force" in picks and "displacement" in picks:
        source, pair = "force-displacement", ("displacement", "force")
    elif "stress" in picks and "strain" in picks:
        source, pair = "stress-strain", ("strain", "stress")
    else:
        found = ", ".join(f"{c.header!r}" + (f" ({c.quantity})" if c.quantity else " (unknown)") for c in cols)
        raise SoftgripError(f"{path.name}: unknown columns {found}; need force and displacement (e.g. force_N, "
                            f"displacement_mm) or stress and strain (e.g. stress_MPa, strain_%), or name them with --column")
    factors, used = {}, {}
    for quantity in pair:
        c = cols[picks[quantity]]
        unit = units.get(quantity) or c.unit
        if not unit:
            raise SoftgripError(f"column {c.header!r} has no unit: write it as e.g. '{c.header} [{_example_unit(quantity)}]' "
                                f"or pass --unit {quantity}={_example_unit(quantity)}")
        factors[quantity] = unit_factor(quantity, unit, c.header)
        used[quantity] = {"header": c.header, "unit": unit}
    values = {q: np.empty(len(rows)) for q in pair}
    for r, (row, number) in enumerate(zip(rows, numbers)):
        for quantity in pair:
            i = picks[quantity]
            try:
                values[quantity][r] = float(row[i].replace(",", ".") if decimal_comma else row[i])
            except (IndexError, ValueError):
                cell = row[i] if i < len(row) else "<missing>"
                raise SoftgripError(f"{path.name} line {number}: {used[quantity]['header']!r} is not a number ({cell!r})") from None
            if not np.isfinite(values[quantity][r]):
                raise SoftgripError(f"{path.name} line {number}: {used[quantity]['header']!r} is not finite ({row[i]!r})")
    x = values[pair[0]] * factors[pair[0]]
    y = values[pair[1]] * factors[pair[1]]
    if source == "force-displacement":
        strain, stress = x / gauge_length, y / (width * thickness)
    else:
        strain, stress = x, y
    ignored = [c.header for i, c in enumerate(cols) if i not in (picks[q] for q in pair)]
    return TensileData(str(path), strain, stress, np.asarray(numbers), source, used, gauge_length, width, thickness, ignored)


# A unit to suggest in messages for a quantity.
def _example_unit(quantity: str) -> str:
    return {"force": "N", "displacement": "mm", "stress": "MPa", "strain": "%", "time": "s"}[quantity]
