"""Hyperelastic finite-element model of the multi-airbag finger (scikit-fem), built from the one box
description softgrip.plant.solid.finger_solid: bending angle, chamber volume, self-contact, blocked force,
deformed shape; cached, parallel and Dask-distributed sweeps."""
from .analysis import COARSE_H, DEFAULT_H, DEFAULT_KAPPA_RATIO, FEInputError, FEResult, analyse
from .cache import Cache, code_version
from .runner import FEJobError, run_designs
from .solver import ConvergenceError

__all__ = ["COARSE_H", "DEFAULT_H", "DEFAULT_KAPPA_RATIO", "Cache", "ConvergenceError", "FEInputError", "FEJobError",
           "FEResult", "analyse", "code_version", "run_designs"]
