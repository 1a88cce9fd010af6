"""Sim-to-real gap diagnosis: replay logs through the plant, locate the residual, attribute it to a
candidate effect, measure how far it shrinks on held-out data (docs/diagnosis.md).

    from softgrip.diagnosis import diagnose
    result = diagnose(["fit.csv"], holdout=["check.csv"])      # a Diagnosis; result.to_dict() is the JSON
"""
from .engine import Diagnosis, diagnose

__all__ = ["Diagnosis", "diagnose"]
