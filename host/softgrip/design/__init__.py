"""Design tools on the reduced-order finger model: predict, sweep, compare with the paper's tables."""
from .sweep import angles_deg, base_design, sweep, vary
from .table import given_comparison, mean_absolute_error, withheld_predictions

__all__ = ["angles_deg", "base_design", "given_comparison", "mean_absolute_error", "sweep", "vary",
           "withheld_predictions"]
