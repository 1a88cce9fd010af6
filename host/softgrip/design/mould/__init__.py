"""The printable mould of a finger design, built from the one finger solid (softgrip.plant.solid) with manifold3d:
parts, printability checks, STL/3MF files, a preview and a casting sheet."""
from .checks import MouldError, check_printable, checked_solid
from .options import SILICONE_DENSITY_ESTIMATE, MouldOptions
from .parts import Mould, Part, build_mould

__all__ = ["SILICONE_DENSITY_ESTIMATE", "Mould", "MouldError", "MouldOptions", "Part", "build_mould",
           "check_printable", "checked_solid"]
