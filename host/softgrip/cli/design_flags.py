"""The design-parameter flags every `design` action shares (lengths in mm) and the design they name."""
from __future__ import annotations

import math
from dataclasses import replace

from ..errors import SoftgripError
from ..units import parse_pressure

GEOM_FLAGS = {"W": "width", "b": "airbag_length", "a": "airbag_width", "H": "airbag_depth", "x": "pitch",
              "height": "height", "bottom": "bottom", "groove": "groove_width", "end": "end_length"}


def add_design_flags(p, extra: dict | None = None) -> None:
    """Adds --base, one flag per geometry length (mm; `extra` adds more: flag -> FingerGeometry field) and --n."""
    p.add_argument("--base", default="final", help="initial (seed 2.1) or final (seed 2.3, default)")
    for flag, field in {**GEOM_FLAGS, **(extra or {})}.items():
        p.add_argument(f"--{flag}", type=float, default=None, help=f"{field} in mm")
    p.add_argument("--n", type=int, default=None, help="number of airbags")


def design_from_args(args, extra: dict | None = None):
    """The base design with every given flag applied (mm -> m); not yet checked (FingerGeometry.check)."""
    from ..design.sweep import base_design
    from ..plant.geometry import MM
    try:
        geom = base_design(args.base)
    except ValueError as exc:
        raise SoftgripError(str(exc)) from None
    changes = {}
    for flag, field in {**GEOM_FLAGS, **(extra or {})}.items():
        value = getattr(args, flag.replace("-", "_"))
        if value is not None:
            if not math.isfinite(value):
                raise SoftgripError(f"--{flag} must be a finite length in mm")
            changes[field] = value * MM
    if args.n is not None:
        changes["n_airbags"] = args.n
    return replace(geom, **changes)


def checked_design_from_args(args):
    """design_from_args, checked: an impossible design is a one-line SoftgripError."""
    geom = design_from_args(args)
    try:
        return geom.check()
    except ValueError as exc:
        raise SoftgripError(f"impossible design: {exc}") from None


def design_pressure(text) -> float:
    """A pressure argument (Pa; kPa, MPa, psi, bar accepted) checked against the design models' range 0..1 MPa."""
    p = parse_pressure(text)
    if not 0.0 <= p <= 1e6:
        raise SoftgripError(f"pressure {text!r} out of the model's range 0..1 MPa")
    return p
