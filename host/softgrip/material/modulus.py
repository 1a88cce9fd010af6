"""The paper's small-strain chain: Young's modulus from the start of the curve, then G = E / (2 (1 + nu))
(Eq. 14, nu = 0.48) and the Neo-Hookean C10 = G / 2, D1 = 0 (Eqs. 9, 10, incompressible).

E is the initial tangent: a least-squares quadratic over 0-10 % strain (from the toe-compensated zero),
its slope where it crosses zero stress; the standard error includes the uncertainty of that crossing. A straight chord over the same range would read low, because rubber softens
from the first percent on (a Neo-Hookean goes as 3G (strain - strain^2 + ...), so a straight line over 0-10 % reads
7-9 % under 3G); the quadratic term takes that bend and leaves the tangent at zero strain (for a Neo-Hookean
it reads 0.7 % low, from the curve's cubic term).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SoftgripError
from .laws import PAPER_POISSON, NeoHookean
from .trimming import pct

SMALL_STRAIN = 0.10       # upper end of the strain range E is taken over
MIN_LINEAR_POINTS = 6


@dataclass
class SmallStrain:
    """E -> G -> C10 of the paper, with the range and the standard error of E."""
    youngs: float             # E, Pa
    youngs_stderr: float      # Pa
    strain_range: tuple       # (0, upper) engineering strain
    points: int
    poisson: float
    shear: float              # G, Pa
    c10: float                # Pa
    d1: float = 0.0

    def law(self) -> NeoHookean:
        """The Neo-Hookean law this chain gives (the paper's model of the material)."""
        return NeoHookean(c10=self.c10)


def youngs_to_neo_hookean(youngs: float, poisson: float = PAPER_POISSON) -> tuple[float, float]:
    """The paper's chain from a Young's modulus (Pa): returns (G, C10) in Pa with G = E / (2 (1 + nu)), C10 = G / 2."""
    shear = youngs / (2.0 * (1.0 + poisson))
    return shear, shear / 2.0


def small_strain(strain: np.ndarray, stress: np.ndarray, poisson: float = PAPER_POISSON, name: str = "data") -> SmallStrain:
    """Young's modulus (Pa) as the initial tangent over 0-10 % strain of stress (Pa); refuses a curve without a linear
    start.
    """
    sel = (strain > 0) & (strain <= SMALL_STRAIN)
    if np.count_nonzero(sel) < MIN_LINEAR_POINTS:
        raise SoftgripError(f"{name}: no linear start, only {np.count_nonzero(sel)} points between 0 and "
                            f"{pct(SMALL_STRAIN)} strain (need {MIN_LINEAR_POINTS}); sample the start more densely")
    x, y = strain[sel], stress[sel]
    coef, cov = np.polyfit(x, y, 2, cov="unscaled")
    dof = max(len(x) - 3, 1)
    s2 = float(np.sum((np.polyval(coef, x) - y) ** 2) / dof)
    e = _tangent_at_zero_stress(coef)
    upper = float(np.max(x))
    end_slope = coef[1] + 2.0 * coef[0] * upper
    if not e > 0 or not 0.5 * e <= end_slope <= 2.0 * e:
        raise SoftgripError(f"{name}: no linear start, the slope changes from {e / 1e6:.3g} MPa at zero stress to "
                            f"{end_slope / 1e6:.3g} MPa at {pct(upper)} strain (more than a factor 2)")
    grad = np.array([(_tangent_at_zero_stress(coef + h) - _tangent_at_zero_stress(coef - h)) / (2 * h[i])
                     for i, h in enumerate(np.diag(1e-6 * np.maximum(np.abs(coef), 1.0)))])
    stderr = float(np.sqrt(max(s2 * grad @ cov @ grad, 0.0)))
    shear, c10 = youngs_to_neo_hookean(e, poisson)
    return SmallStrain(e, stderr, (0.0, upper), int(len(x)), poisson, shear, c10)


# Slope of a quadratic (numpy order: c2, c1, c0) where it crosses zero stress nearest zero strain.
def _tangent_at_zero_stress(coef) -> float:
    c2, c1, c0 = (float(c) for c in coef)
    roots = np.roots([c2, c1, c0]) if c2 != 0 else np.array([-c0 / c1])
    roots = roots[np.isreal(roots)].real
    if roots.size == 0:
        return float("nan")
    r = roots[np.argmin(np.abs(roots))]
    return c1 + 2.0 * c2 * r
