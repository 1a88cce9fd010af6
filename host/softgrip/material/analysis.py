"""One tensile test from file to recommendation: read, trim, small-strain chain, fits, choice."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fitting import MODEL_KEYS, Fit, Reference, fit_all, recommend
from .modulus import SmallStrain, small_strain
from .tensile import TensileData, read_tensile
from .trimming import Trimmed, trim

CHECK_STRAINS = (1.0, 2.0, 3.0)   # where the small-strain Neo-Hookean is compared with the data (100-300 %)


@dataclass
class Analysis:
    data: TensileData
    trimmed: Trimmed
    small: SmallStrain
    fits: list[Fit]
    reference: Reference
    chosen: Fit
    reason: str
    chain_error: dict          # strain -> (small-strain Neo-Hookean - data) / data, at 100/200/300 % within the data


# Runs the whole analysis on a file; keys picks the models (expand "ogden" to both Ogden fits, "all" to every model).
def analyse_file(path, *, models: str = "all", **read_options) -> Analysis:
    return analyse(read_tensile(path, **read_options), models)


# Runs the analysis on data already read.
def analyse(data: TensileData, models: str = "all") -> Analysis:
    keys = model_keys(models)
    cut = trim(data)
    name = data.path.rsplit("/", 1)[-1]
    small = small_strain(cut.strain, cut.stress, name=name)
    fits, reference = fit_all(cut.strain, cut.stress, cut.noise, cut.zero_stderr, keys)
    chosen, reason = recommend(fits)
    return Analysis(data, cut, small, fits, reference, chosen, reason, chain_error(small, reference))


# The fit keys for a --model choice.
def model_keys(models: str) -> tuple[str, ...]:
    if models == "all":
        return MODEL_KEYS
    if models == "ogden":
        return ("ogden-1", "ogden-2")
    if models in MODEL_KEYS:
        return (models,)
    raise ValueError(f"unknown model {models!r}")


# How far the paper's small-strain Neo-Hookean is from the (smoothed) data at 100, 200, 300 % strain.
def chain_error(small: SmallStrain, reference: Reference) -> dict:
    out = {}
    for strain in CHECK_STRAINS:
        if strain <= reference.strain[-1]:
            data = float(np.interp(strain, reference.strain, reference.smooth))
            out[strain] = float(small.law().uniaxial(1.0 + strain) / data - 1.0)
    return out
