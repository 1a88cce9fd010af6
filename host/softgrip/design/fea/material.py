"""Second Piola-Kirchhoff stress and tangent of any softgrip.material.laws law for the finite-element model.

The laws are incompressible; the FE splits W = W_iso(C_bar) + U(theta) with C_bar = J^(-2/3) C and a
volumetric U = kappa/2 (theta - 1)^2 on the element's mean dilatation theta (Q1/P0, Simo-Taylor-Pister),
which keeps the Q1 hexahedra free of volumetric locking as kappa/mu grows. The stress of the isochoric part
comes in closed form from each law; the material tangent is its central difference in C (six directions),
which serves every law alike, Ogden's principal-stretch form included.
"""
from __future__ import annotations

import numpy as np

from ...material.laws import MooneyRivlin, NeoHookean, Ogden, Yeoh

VOIGT = [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2)]
_FD_STEP = 1e-6


def _det(a):
    return (a[..., 0, 0] * (a[..., 1, 1] * a[..., 2, 2] - a[..., 1, 2] * a[..., 2, 1])
            - a[..., 0, 1] * (a[..., 1, 0] * a[..., 2, 2] - a[..., 1, 2] * a[..., 2, 0])
            + a[..., 0, 2] * (a[..., 1, 0] * a[..., 2, 1] - a[..., 1, 1] * a[..., 2, 0]))


# Inverse of 3x3 matrices (..., 3, 3) by cofactors (numpy's batched LAPACK call is slow for 3x3).
def inv3(a):
    c = np.empty_like(a)
    c[..., 0, 0] = a[..., 1, 1] * a[..., 2, 2] - a[..., 1, 2] * a[..., 2, 1]
    c[..., 0, 1] = a[..., 0, 2] * a[..., 2, 1] - a[..., 0, 1] * a[..., 2, 2]
    c[..., 0, 2] = a[..., 0, 1] * a[..., 1, 2] - a[..., 0, 2] * a[..., 1, 1]
    c[..., 1, 0] = a[..., 1, 2] * a[..., 2, 0] - a[..., 1, 0] * a[..., 2, 2]
    c[..., 1, 1] = a[..., 0, 0] * a[..., 2, 2] - a[..., 0, 2] * a[..., 2, 0]
    c[..., 1, 2] = a[..., 0, 2] * a[..., 1, 0] - a[..., 0, 0] * a[..., 1, 2]
    c[..., 2, 0] = a[..., 1, 0] * a[..., 2, 1] - a[..., 1, 1] * a[..., 2, 0]
    c[..., 2, 1] = a[..., 0, 1] * a[..., 2, 0] - a[..., 0, 0] * a[..., 2, 1]
    c[..., 2, 2] = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    return c / _det(a)[..., None, None]


# 2 dW/dC_bar of the law at isochoric right Cauchy-Green tensors cbar (..., 3, 3).
def isochoric_stress(law, cbar):
    eye = np.eye(3)
    if isinstance(law, Ogden):
        lam2, vec = np.linalg.eigh(cbar)
        lam = np.sqrt(np.maximum(lam2, 1e-300))
        coef = sum(2.0 * m / a * lam ** (a - 2.0) for m, a in zip(law.mu, law.alpha))   # (1/lam) dW/dlam
        return np.einsum("...ia,...a,...ja->...ij", vec, coef, vec)
    i1 = np.trace(cbar, axis1=-2, axis2=-1)
    if isinstance(law, NeoHookean):
        w1, w2 = law.c10 + 0 * i1, 0 * i1
    elif isinstance(law, MooneyRivlin):
        w1, w2 = law.c10 + 0 * i1, law.c01 + 0 * i1
    elif isinstance(law, Yeoh):
        x = i1 - 3.0
        w1, w2 = law.c10 + 2.0 * law.c20 * x + 3.0 * law.c30 * x * x, 0 * i1
    else:
        raise ValueError(f"the FE model has no stress for material law {getattr(law, 'name', law)!r}")
    return 2.0 * (w1[..., None, None] * eye + w2[..., None, None] * (i1[..., None, None] * eye - cbar))


# S (..., 3, 3) at right Cauchy-Green C with the element pressures p held fixed.
def stress(law, c, p):
    j = np.sqrt(np.maximum(_det(c), 1e-300))
    cinv = inv3(c)
    jm23 = j ** (-2.0 / 3.0)
    sbar = isochoric_stress(law, jm23[..., None, None] * c)
    dev = sbar - ((sbar * c).sum((-2, -1)) / 3.0)[..., None, None] * cinv
    return jm23[..., None, None] * dev + (p * j)[..., None, None] * cinv


def to_voigt(s):
    return np.stack([s[..., i, j] for i, j in VOIGT], axis=-1)


# S in Voigt form (..., 6) and the tangent dS/dE (..., 6, 6) for E in engineering-shear Voigt form.
def stress_and_tangent(law, c, p):
    s = to_voigt(stress(law, c, p))
    d = np.empty(s.shape + (6,))
    for col, (i, j) in enumerate(VOIGT):
        dc = np.zeros((3, 3))
        if i == j:
            dc[i, i] = 2.0 * _FD_STEP      # dE_ii = h  ->  dC_ii = 2 h
        else:
            dc[i, j] = dc[j, i] = _FD_STEP  # d(2 E_ij) = h  ->  dC_ij = dC_ji = h
        d[..., col] = (to_voigt(stress(law, c + dc, p)) - to_voigt(stress(law, c - dc, p))) / (2.0 * _FD_STEP)
    return s, d
