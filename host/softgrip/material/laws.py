"""Incompressible isotropic hyperelastic laws (Abaqus conventions), SI units (Pa).

Each law gives the nominal (engineering) stress for uniaxial tension and for plane-strain tension as a
function of the stretch lambda, and its initial shear modulus. The plant, the design tools and the
diagnosis take any of them; the paper's Neo-Hookean silicone is the default.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

PAPER_E = 0.67441e6      # Pa, Young's modulus from the paper's tensile test
PAPER_POISSON = 0.48


@dataclass(frozen=True)
class NeoHookean:
    """W = C10 (I1 - 3)."""
    c10: float
    name: str = field(default="neo-hookean", init=False)

    @property
    def shear_modulus(self) -> float:
        """Initial shear modulus G, Pa."""
        return 2.0 * self.c10

    def uniaxial(self, stretch):
        """Nominal (engineering) stress, Pa, in incompressible uniaxial tension at stretch (dimensionless)."""
        lam = np.asarray(stretch, dtype=float)
        return 2.0 * self.c10 * (lam - lam ** -2)

    def plane_strain(self, stretch):
        """Nominal stress, Pa, in incompressible plane-strain (pure shear) tension at stretch (dimensionless)."""
        lam = np.asarray(stretch, dtype=float)
        return 2.0 * self.c10 * (lam - lam ** -3)


@dataclass(frozen=True)
class MooneyRivlin:
    """W = C10 (I1 - 3) + C01 (I2 - 3)."""
    c10: float
    c01: float
    name: str = field(default="mooney-rivlin", init=False)

    @property
    def shear_modulus(self) -> float:
        """Initial shear modulus G, Pa."""
        return 2.0 * (self.c10 + self.c01)

    def uniaxial(self, stretch):
        """Nominal (engineering) stress, Pa, in incompressible uniaxial tension at stretch (dimensionless)."""
        lam = np.asarray(stretch, dtype=float)
        return 2.0 * (lam - lam ** -2) * (self.c10 + self.c01 / lam)

    def plane_strain(self, stretch):
        """Nominal stress, Pa, in incompressible plane-strain (pure shear) tension at stretch (dimensionless)."""
        lam = np.asarray(stretch, dtype=float)
        return 2.0 * (self.c10 + self.c01) * (lam - lam ** -3)


@dataclass(frozen=True)
class Yeoh:
    """W = C10 (I1 - 3) + C20 (I1 - 3)^2 + C30 (I1 - 3)^3."""
    c10: float
    c20: float
    c30: float
    name: str = field(default="yeoh", init=False)

    @property
    def shear_modulus(self) -> float:
        """Initial shear modulus G, Pa."""
        return 2.0 * self.c10

    def _dw_di1(self, i1):
        x = i1 - 3.0
        return self.c10 + 2.0 * self.c20 * x + 3.0 * self.c30 * x * x

    def uniaxial(self, stretch):
        """Nominal (engineering) stress, Pa, in incompressible uniaxial tension at stretch (dimensionless)."""
        lam = np.asarray(stretch, dtype=float)
        return 2.0 * (lam - lam ** -2) * self._dw_di1(lam ** 2 + 2.0 / lam)

    def plane_strain(self, stretch):
        """Nominal stress, Pa, in incompressible plane-strain (pure shear) tension at stretch (dimensionless)."""
        lam = np.asarray(stretch, dtype=float)
        return 2.0 * (lam - lam ** -3) * self._dw_di1(lam ** 2 + 1.0 + lam ** -2)


@dataclass(frozen=True)
class Ogden:
    """W = sum 2 mu_i / alpha_i^2 (l1^a_i + l2^a_i + l3^a_i - 3)."""
    mu: tuple[float, ...]
    alpha: tuple[float, ...]
    name: str = field(default="ogden", init=False)

    @property
    def shear_modulus(self) -> float:
        """Initial shear modulus G, Pa."""
        return float(sum(self.mu))

    def uniaxial(self, stretch):
        """Nominal (engineering) stress, Pa, in incompressible uniaxial tension at stretch (dimensionless)."""
        lam = np.asarray(stretch, dtype=float)
        return sum(2.0 * m / a * (lam ** (a - 1.0) - lam ** (-a / 2.0 - 1.0)) for m, a in zip(self.mu, self.alpha))

    def plane_strain(self, stretch):
        """Nominal stress, Pa, in incompressible plane-strain (pure shear) tension at stretch (dimensionless)."""
        lam = np.asarray(stretch, dtype=float)
        return sum(2.0 * m / a * (lam ** (a - 1.0) - lam ** (-a - 1.0)) for m, a in zip(self.mu, self.alpha))


LAWS = {"neo-hookean": NeoHookean, "mooney-rivlin": MooneyRivlin, "yeoh": Yeoh, "ogden": Ogden}


def paper_silicone() -> NeoHookean:
    """The paper's silicone: E = 0.67441 MPa, Poisson 0.48 -> G = E / (2 (1 + nu)), C10 = G / 2 (Pa)."""
    g = PAPER_E / (2.0 * (1.0 + PAPER_POISSON))
    return NeoHookean(c10=g / 2.0)


def law_to_dict(law) -> dict:
    """Serialises a law for the plant's TOML config: {"model": name, <parameters>} (moduli in Pa)."""
    d = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(law).items() if k != "name"}
    return {"model": law.name, **d}


def law_from_dict(d: dict):
    """Builds a law from its config form (moduli in Pa); unknown models, unknown or missing parameters raise ValueError.
    """
    d = dict(d)
    model = d.pop("model", "neo-hookean")
    if model not in LAWS:
        raise ValueError(f"unknown material model {model!r}; choose one of {', '.join(LAWS)}")
    wanted = {f for f in LAWS[model].__dataclass_fields__ if f != "name"}
    unknown, missing = sorted(set(d) - wanted), sorted(wanted - set(d))
    if unknown or missing:
        what = "; ".join(x for x in (unknown and f"unknown {', '.join(unknown)}", missing and f"missing {', '.join(missing)}") if x)
        raise ValueError(f"material model {model!r} takes {', '.join(sorted(wanted))}: {what}")
    try:
        if model == "ogden":
            mu, alpha = tuple(float(v) for v in d["mu"]), tuple(float(v) for v in d["alpha"])
            if not mu or len(mu) != len(alpha):
                raise ValueError("ogden needs mu and alpha lists of the same non-zero length")
            return Ogden(mu=mu, alpha=alpha)
        return LAWS[model](**{k: float(v) for k, v in d.items()})
    except TypeError as exc:
        raise ValueError(f"material model {model!r}: parameters must be numbers ({exc})") from None
