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
    """The whole analysis of one tensile test: the data, its trimmed curve, the small-strain chain, the fits, the
    smoothed reference, the recommended fit and why, and the chain's error.
    """
    data: TensileData
    trimmed: Trimmed
    small: SmallStrain
    fits: list[Fit]
    reference: Reference
    chosen: Fit
    reason: str
    chain_error: dict          # strain -> (small-strain Neo-Hookean - data) / data, at 100/200/300 % within the data


def analyse_file(path, *, models: str = "all", **read_options) -> Analysis:
    """Runs the whole analysis on a file; `models` picks the models ("ogden" expands to both Ogden fits, "all" to every
    model); read_options go to read_tensile (lengths in m).
    """
    return analyse(read_tensile(path, **read_options), models)


def analyse(data: TensileData, models: str = "all") -> Analysis:
    """Runs the analysis on data already read."""
    keys = model_keys(models)
    cut = trim(data)
    name = data.path.rsplit("/", 1)[-1]
    small = small_strain(cut.strain, cut.stress, name=name)
    fits, reference = fit_all(cut.strain, cut.stress, cut.noise, cut.zero_stderr, keys)
    chosen, reason = recommend(fits)
    return Analysis(data, cut, small, fits, reference, chosen, reason, chain_error(small, reference))


def model_keys(models: str) -> tuple[str, ...]:
    """The fit keys for a --model choice."""
    if models == "all":
        return MODEL_KEYS
    if models == "ogden":
        return ("ogden-1", "ogden-2")
    if models in MODEL_KEYS:
        return (models,)
    raise ValueError(f"unknown model {models!r}")


def chain_error(small: SmallStrain, reference: Reference) -> dict:
    """How far the paper's small-strain Neo-Hookean is from the (smoothed) data at 100, 200, 300 % strain: strain ->
    relative stress error (dimensionless).
    """
    out = {}
    for strain in CHECK_STRAINS:
        if strain <= reference.strain[-1]:
            data = float(np.interp(strain, reference.strain, reference.smooth))
            out[strain] = float(small.law().uniaxial(1.0 + strain) / data - 1.0)
    return out
