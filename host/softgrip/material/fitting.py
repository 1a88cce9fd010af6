"""Least-squares fits of the hyperelastic laws to a uniaxial curve (nominal stress against stretch).

Each fit also frees the zero of strain (a shift of the toe-compensated origin), so the uncertainty of
where the specimen took up its slack is in the parameters' covariance instead of biasing them unseen. The
toe compensation's own estimate enters as a Gaussian prior on that shift (one extra residual row), which
keeps a law that cannot follow the curve from buying a better fit by moving the zero.
Residuals are plain stress differences: a load cell's noise is the same at every load, so ordinary least
squares is the maximum-likelihood fit and the Jacobian covariance s^2 (J^T J)^-1 gives the standard errors.
The Neo-Hookean, Mooney-Rivlin and Yeoh stresses are linear in their constants (started from the linear
solution); the Ogden exponents are found by a grid over alpha with the moduli solved linearly, then refined.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import savgol_coeffs, savgol_filter

from .laws import MooneyRivlin, NeoHookean, Ogden, Yeoh

BAND = 0.05                          # the agreement band: within 5 % of the data
STABILITY_STRETCH_MIN = 0.7          # Drucker stability is checked from 30 % compression to the largest stretch
SIGNIFICANCE = 2.0                   # a parameter is significant when |value| > 2 standard errors
MODEL_KEYS = ("neo-hookean", "mooney-rivlin", "yeoh", "ogden-1", "ogden-2")
LINEAR = ("neo-hookean", "mooney-rivlin", "yeoh")
SHIFT_LIMIT = 5.0                    # the fitted zero may move at most 5 standard errors of the toe estimate...
MAX_SHIFT = 0.05                     # ...and never more than 5 % strain


@dataclass(frozen=True)
class Model:
    """One fittable model: its key, parameter names, each parameter's unit ("Pa" or "") and a short description."""
    key: str                         # the fit's name, e.g. "ogden-2"
    names: tuple[str, ...]           # parameter names, as in the law's config form (ogden: mu1, alpha1, ...)
    units: tuple[str, ...]           # "Pa" or "" for each parameter
    terms: str                       # a short description for the report


MODELS = {
    "neo-hookean": Model("neo-hookean", ("c10",), ("Pa",), "W = C10 (I1-3)"),
    "mooney-rivlin": Model("mooney-rivlin", ("c10", "c01"), ("Pa", "Pa"), "W = C10 (I1-3) + C01 (I2-3)"),
    "yeoh": Model("yeoh", ("c10", "c20", "c30"), ("Pa",) * 3, "W = C10 (I1-3) + C20 (I1-3)^2 + C30 (I1-3)^3"),
    "ogden-1": Model("ogden-1", ("mu1", "alpha1"), ("Pa", ""), "1-term Ogden"),
    "ogden-2": Model("ogden-2", ("mu1", "alpha1", "mu2", "alpha2"), ("Pa", "", "Pa", ""), "2-term Ogden"),
}


@dataclass
class Fit:
    """One model's least-squares fit and how far it can be trusted."""
    key: str
    law: object
    names: tuple
    units: tuple
    values: np.ndarray
    stderr: np.ndarray
    correlation: np.ndarray
    rms: float                       # Pa
    rms_relative: float              # rms / peak stress
    max_deviation: float             # largest |model - smoothed data| / smoothed data over the resolvable points
    aic: float
    bic: float
    within: dict                     # {"from_strain", "to_strain", "fraction", "whole_range"}
    stable: bool
    stability_note: str
    significant: bool
    significance_note: str
    shift: float                     # zero-strain correction found by the fit (true zero at -shift on the data axis)
    shift_stderr: float
    problems: list = field(default_factory=list)

    @property
    def valid(self) -> bool:
        """True when the fit has no problems (the problems list is empty)."""
        return not self.problems

    def stress(self, strain) -> np.ndarray:
        """Model stress (Pa) at the data's engineering strains (including the fitted zero shift)."""
        return self.law.uniaxial(stretch_of(np.asarray(strain, dtype=float), self.shift))


def make_law(key: str, p):
    """Builds the law of a model from its parameter vector (moduli in Pa, Ogden exponents dimensionless)."""
    p = [float(v) for v in p]
    if key == "neo-hookean":
        return NeoHookean(c10=p[0])
    if key == "mooney-rivlin":
        return MooneyRivlin(c10=p[0], c01=p[1])
    if key == "yeoh":
        return Yeoh(c10=p[0], c20=p[1], c30=p[2])
    return Ogden(mu=tuple(p[0::2]), alpha=tuple(p[1::2]))


def linear_basis(key: str, lam: np.ndarray) -> np.ndarray:
    """Columns of nominal stress (Pa per Pa) per unit of each constant of a linear model, at stretches lam."""
    g = 2.0 * (lam - lam ** -2)
    if key == "neo-hookean":
        return g[:, None]
    if key == "mooney-rivlin":
        return np.column_stack([g, g / lam])
    x = lam ** 2 + 2.0 / lam - 3.0
    return np.column_stack([g, 2.0 * g * x, 3.0 * g * x * x])


# Stress of one Ogden term per unit mu, and its derivative in alpha per unit mu.
def _ogden_term(lam, alpha):
    a, b = lam ** (alpha - 1.0), lam ** (-alpha / 2.0 - 1.0)
    ln = np.log(lam)
    unit = 2.0 / alpha * (a - b)
    d_alpha = -unit / alpha + 2.0 / alpha * (ln * a + 0.5 * ln * b)
    return unit, d_alpha


# Jacobian of the Ogden stress in (mu1, alpha1, mu2, alpha2, ...).
def _ogden_jac(p, lam):
    cols = []
    for mu, alpha in zip(p[0::2], p[1::2]):
        unit, d_alpha = _ogden_term(lam, alpha)
        cols += [unit, mu * d_alpha]
    return np.column_stack(cols)


# Starting points for the Ogden fits: the best alpha combinations of a grid, with mu solved linearly.
def _ogden_starts(lam, stress, terms: int, keep: int = 3):
    grid = [a for a in np.arange(-10.0, 12.01, 0.5) if abs(a) > 0.1]
    units = {a: _ogden_term(lam, a)[0] for a in grid}
    combos = [(a,) for a in grid] if terms == 1 else [(a, b) for i, a in enumerate(grid) for b in grid[i + 1:]]
    scored = []
    for combo in combos:
        basis = np.column_stack([units[a] for a in combo])
        mu, *_ = np.linalg.lstsq(basis, stress, rcond=None)
        scored.append((float(np.sum((basis @ mu - stress) ** 2)), combo, mu))
    scored.sort(key=lambda s: s[0])
    return [np.ravel(np.column_stack([mu, combo])) for _, combo, mu in scored[:keep]]


def stretch_of(strain: np.ndarray, shift: float) -> np.ndarray:
    """Stretch at the data's strains when the true zero strain lies at -shift on the data's axis (slack: no stress)."""
    return 1.0 + np.maximum(strain + shift, 0.0)


# Jacobian of the model stress in (law parameters..., zero shift) at the data's strains, plus the prior's row.
def _jacobian(key: str, q: np.ndarray, strain: np.ndarray, prior: float) -> np.ndarray:
    lam = stretch_of(strain, q[-1])
    params = linear_basis(key, lam) if key in LINEAR else _ogden_jac(q[:-1], lam)
    law, h = make_law(key, q[:-1]), 1e-6
    slope = (law.uniaxial(lam + h) - law.uniaxial(lam - h)) / (2 * h) * (strain + q[-1] > 0)
    prior_row = np.zeros((1, len(q)))
    prior_row[0, -1] = prior
    return np.vstack([np.column_stack([params, slope]), prior_row])


# Least-squares fit of one model with a free zero-strain shift (prior weight: noise / zero stderr);
# returns (parameters + shift, Jacobian, SSR of the data alone).
def _solve(key: str, strain: np.ndarray, stress: np.ndarray, prior: float, limit: float):
    lam = 1.0 + strain
    if key in LINEAR:
        p0, *_ = np.linalg.lstsq(linear_basis(key, lam), stress, rcond=None)
        starts, low, high = [np.append(p0, 0.0)], np.full(len(p0), -np.inf), np.full(len(p0), np.inf)
    else:
        terms = 1 if key == "ogden-1" else 2
        starts = [np.append(p0, 0.0) for p0 in _ogden_starts(lam, stress, terms)]
        low, high = _ogden_bounds(terms, -1), _ogden_bounds(terms, 1)
    bounds = (np.append(low, -limit), np.append(high, limit))

    def residual(q):
        fit = make_law(key, q[:-1]).uniaxial(stretch_of(strain, q[-1])) - stress
        return np.append(fit, prior * q[-1])

    best = None
    for q0 in starts:
        res = least_squares(residual, q0, jac=lambda q: _jacobian(key, q, strain, prior), method="trf",
                            x_scale="jac", bounds=bounds, max_nfev=2000)
        if best is None or res.cost < best.cost:
            best = res
    return best.x, _jacobian(key, best.x, strain, prior), float(np.sum(best.fun[:-1] ** 2))


# Bounds keeping Ogden exponents in a sane range (|alpha| <= 30) with free moduli.
def _ogden_bounds(terms: int, sign: int):
    return np.array([sign * np.inf, sign * 30.0] * terms)


class Reference:
    """The data smoothed (Savitzky-Golay, order 2) to judge a model against, and where 5 % of it is resolvable."""

    def __init__(self, strain: np.ndarray, stress: np.ndarray, noise: float):
        n = len(strain)
        window = max(7, (n // 50) | 1)
        window = min(window, n - 1 if n % 2 == 0 else n)
        self.strain = strain
        self.smooth = savgol_filter(stress, window, 2)
        self.raw_noise = noise
        self.noise = noise * float(np.linalg.norm(savgol_coeffs(window, 2)))
        self.resolvable = BAND * np.abs(self.smooth) >= 3.0 * self.noise
        idx = np.flatnonzero(self.resolvable)
        self.resolvable_from = float(strain[idx[0]]) if idx.size else float("nan")

    def agreement(self, model_stress: np.ndarray) -> tuple[dict, float]:
        """The longest run of resolvable points where the model stress (Pa) is within the band, and the fraction within.
        """
        dev = np.abs(model_stress - self.smooth) / np.maximum(np.abs(self.smooth), 1e-300)
        ok = (dev <= BAND) & self.resolvable
        best, start = (0, -1, -1), None
        for i, good in enumerate(np.append(ok, False)):
            if good and start is None:
                start = i
            elif not good and start is not None:
                span = self.strain[i - 1] - self.strain[start]
                if span > best[0] or best[1] < 0:
                    best = (span, start, i - 1)
                start = None
        res = self.resolvable
        max_dev = float(np.max(dev[res])) if res.any() else float("nan")
        if best[1] < 0:
            return {"from_strain": None, "to_strain": None, "fraction": 0.0, "whole_range": False}, max_dev
        lo, hi = float(self.strain[best[1]]), float(self.strain[best[2]])
        first, last = np.flatnonzero(res)[[0, -1]]
        within = {"from_strain": lo, "to_strain": hi, "fraction": float(np.mean(ok[res])),
                  "whole_range": bool(best[1] == first and best[2] == last)}
        return within, max_dev


def stability(law, stretch_max: float) -> tuple[bool, str]:
    """Drucker stability: nominal stress rises with stretch in uniaxial and plane-strain tension/compression, checked up
    to stretch_max; returns (stable, note).
    """
    lam = np.linspace(STABILITY_STRETCH_MIN, stretch_max, 2000)
    for mode in ("uniaxial", "plane_strain"):
        slope = np.gradient(getattr(law, mode)(lam), lam)
        bad = np.flatnonzero(slope <= 0)
        if bad.size:
            return False, f"{mode.replace('_', '-')} stress stops rising at stretch {lam[bad[0]]:.3g}"
    return True, f"stable in uniaxial and plane-strain stretch {STABILITY_STRETCH_MIN:g}-{stretch_max:.3g}"


def fit_model(key: str, strain: np.ndarray, stress: np.ndarray, reference: Reference, zero_stderr: float) -> Fit:
    """Fits one model to strain/stress (Pa) data and judges it (uncertainty, residual, 5 % range, validity)."""
    spec = MODELS[key]
    limit = min(SHIFT_LIMIT * zero_stderr, MAX_SHIFT)
    q, jac, ssr = _solve(key, strain, stress, reference.raw_noise / zero_stderr, limit)
    n, k = len(stress), len(q)
    s2 = ssr / max(n - k, 1)
    cov = s2 * np.linalg.pinv(jac.T @ jac)
    stderr_all = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(stderr_all, stderr_all)
    p, stderr, shift, shift_err = q[:-1], stderr_all[:-1], float(q[-1]), float(stderr_all[-1])
    law = make_law(key, p)
    model_stress = law.uniaxial(stretch_of(strain, shift))
    rms = float(np.sqrt(ssr / n))
    peak = float(np.max(stress))
    within, max_dev = reference.agreement(model_stress)
    stable, stable_note = stability(law, float(np.max(stretch_of(strain, shift))))
    weak = [f"{name} ({abs(v) / s:.1f} sigma)" if s > 0 else name
            for name, v, s in zip(spec.names, p, stderr) if not abs(v) > SIGNIFICANCE * s]
    sig_note = "all parameters significant" if not weak else "not significant: " + ", ".join(weak)
    problems = []
    if not law.shear_modulus > 0:
        problems.append(f"initial shear modulus {law.shear_modulus / 1e6:.3g} MPa is not positive")
    if not stable:
        problems.append("Drucker-unstable: " + stable_note)
    if weak:
        problems.append(sig_note)
    if abs(shift) > 0.99 * limit:
        problems.append(f"cannot follow the curve's start: its zero of strain ran to the {100 * limit:.2g} % limit "
                        f"({SHIFT_LIMIT:g} standard errors of the toe compensation)")
    aic = n * np.log(ssr / n) + 2 * k
    bic = n * np.log(ssr / n) + k * np.log(n)
    return Fit(key, law, spec.names, spec.units, p, stderr, corr, rms, rms / peak, max_dev, float(aic), float(bic),
               within, stable, stable_note, not weak, sig_note, shift, shift_err, problems)


def fit_all(strain, stress, noise: float, zero_stderr: float, keys=MODEL_KEYS) -> tuple[list[Fit], Reference]:
    """Fits the chosen models (all five by default) to strain/stress (Pa); noise is the stress noise (Pa rms),
    zero_stderr the toe compensation's standard error (strain).
    """
    reference = Reference(strain, stress, noise)
    return [fit_model(k, strain, stress, reference, zero_stderr) for k in keys], reference


def recommend(fits: list[Fit]) -> tuple[Fit, str]:
    """Picks the model to use: the lowest BIC among physically valid fits with all parameters significant; returns (fit,
    reason).
    """
    valid = sorted((f for f in fits if f.valid), key=lambda f: f.bic)
    rejected = "; ".join(f"{f.key}: {', '.join(f.problems)}" for f in fits if not f.valid)
    if not valid:
        best = min(fits, key=lambda f: f.bic)
        return best, (f"no fit is both valid and significant ({rejected}); {best.key} has the lowest BIC "
                      f"- check the data before trusting it")
    best = valid[0]
    why = (f"lowest BIC ({best.bic:.1f}) among the fits with all parameters significant (|value| > "
           f"{SIGNIFICANCE:g} standard errors), a positive initial shear modulus and Drucker stability "
           f"({best.stability_note})")
    if len(valid) > 1:
        why += f"; next {valid[1].key} at BIC +{valid[1].bic - best.bic:.1f}"
    w = best.within
    if w["from_strain"] is not None:
        why += f"; within 5 % of the data from {100 * w['from_strain']:.3g} % to {100 * w['to_strain']:.3g} % strain"
    if rejected:
        why += f". Rejected: {rejected}"
    return best, why
