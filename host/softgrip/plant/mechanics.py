"""Reduced-order quasi-static mechanics of the multi-airbag finger (vectorised with numpy).

Per airbag, two physical mechanisms open the chamber into a wedge (the finger's bending):

1. Section bending (moment balance). The pressure on the airbag's end wall, F = p (b H - A_passage)
   (seed Eqs. 18-21), acts at the airbag's mid-depth, a lever e above the strain-limiting layer's
   mid-plane, which is the neutral plane. The moment M = F e is resisted by the hyperelastic stretch of
   the material above the neutral plane over the airbag's length a: sidewalls 2 d wide (uniaxial law),
   the top face k_face W wide (uniaxial law) and the strain-limiting layer's own bending. The stretch at
   height z is lambda(z) = 1 + theta_s (z - z_n) / a; M_resist(theta_s) = M is solved by bisection.
2. Wall bulging. The end walls (thickness d_w = (x - a - g)/2) bulge under p as two-way plates (span b
   between the sidewalls, span H between the faces), with elastic edge restraint from the sidewalls/faces
   and membrane stiffening from the law's plane-strain response; two walls of mean bulge w open the
   chamber like a wedge of the same volume: theta_w = 2 w / e.

theta_airbag = k_section * theta_s + k_wall * theta_w and the finger angle is n * theta_airbag.
k_section, k_wall, k_membrane and k_face (top-face effective width) are the four calibration
factors (fitted on seed Tables 1, 2, 4, 5; see docs/plant.md). Everything is SI; the material is any law of softgrip.material.laws.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import FingerGeometry

_ZQ, _WQ = np.polynomial.legendre.leggauss(12)


@dataclass(frozen=True)
class Calibration:
    """The five fitted, dimensionless calibration factors of the reduced-order mechanics."""
    k_section: float = 3.1755   # fitted: effective gauge-length factor of the section bending
    k_wall: float = 0.57939    # fitted: share of the wall bulge that opens the wedge
    k_membrane: float = 10.268  # fitted: membrane stiffening factor of the bulging walls
    k_face: float = 0.51430     # fitted: effective-width (shear-lag) fraction of the top face
    k_contact: float = 1.4274   # fitted on the FE groove-gap path (initial design): bulge over the plate model's peak


DEFAULT_CALIBRATION = Calibration()


def geometry_arrays(geoms) -> dict:
    """Geometry fields (m, m^2, the airbag count as a float) as broadcastable float arrays, for one design or many."""
    if isinstance(geoms, FingerGeometry):
        geoms = [geoms]
    names = ["width", "airbag_length", "airbag_width", "airbag_depth", "n_airbags", "pitch", "height",
             "bottom", "groove_width", "groove_depth", "end_length", "passage_area"]
    return {k: np.array([getattr(g, k) for g in geoms], dtype=float) for k in names}


# Vectorised bisection for increasing f on [lo, hi].
def _bisect(f, lo, hi, iterations=48):
    lo = np.array(lo, dtype=float)
    hi = np.array(hi, dtype=float)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        pos = f(mid) > 0.0
        hi = np.where(pos, mid, hi)
        lo = np.where(pos, lo, mid)
    return 0.5 * (lo + hi)


# Gauss-Legendre integral of f(z) over [z0, z1] (arrays), 12 points.
def _integrate(f, z0, z1):
    half = 0.5 * (z1 - z0)
    z = half[..., None] * _ZQ + (0.5 * (z1 + z0))[..., None]
    return (f(z) * _WQ).sum(-1) * half


def drive_moment(g: dict, p):
    """Drive moment per airbag (N m) at gauge pressure p (Pa), M = p (b H - A_passage) e, and its lever e (m)."""
    e = g["airbag_depth"] / 2.0 + g["bottom"] / 2.0
    return p * (g["airbag_length"] * g["airbag_depth"] - g["passage_area"]) * e, e


def section_moment(g: dict, theta_s, law, k_face=1.0):
    """Resisting moment (N m) of one airbag section at wedge opening theta_s (rad), hyperelastic."""
    b, a, H, W = g["airbag_length"], g["airbag_width"], g["airbag_depth"], g["width"]
    ts, h = g["bottom"], g["height"]
    d = (W - b) / 2.0
    zn = ts / 2.0
    th = np.asarray(theta_s)[..., None]

    def stretch(z):
        return np.maximum(1.0 + th * (z - zn[..., None]) / a[..., None], 0.05)

    side = _integrate(lambda z: law.uniaxial(stretch(z)) * (z - zn[..., None]), ts + 0 * th[..., 0], ts + H + 0 * th[..., 0])
    top = _integrate(lambda z: law.uniaxial(stretch(z)) * (z - zn[..., None]), ts + H + 0 * th[..., 0], h + 0 * th[..., 0])
    base = _integrate(lambda z: law.plane_strain(stretch(z)) * (z - zn[..., None]), 0 * th[..., 0], ts + 0 * th[..., 0])
    return 2.0 * d * side + W * (k_face * top + base)


def section_rotation(g: dict, moment, law, k_face=1.0, theta_max=3.0):
    """Section rotation per airbag (rad) that balances moment M (N m), by bisection up to theta_max (rad)."""
    moment = np.asarray(moment, dtype=float)
    zero = np.zeros(np.broadcast(moment, g["width"]).shape)
    sign = np.sign(moment)
    target = np.abs(moment)
    theta = _bisect(lambda t: section_moment(g, t, law, k_face) - target, zero, zero + theta_max)
    return sign * theta


def wall_bulge(g: dict, p, law, k_membrane=DEFAULT_CALIBRATION.k_membrane):
    """Mean bulge (m) of an airbag end wall under pressure p (Pa gauge): two-way plate, edge restraint, membrane."""
    b, a, H = g["airbag_length"], g["airbag_width"], g["airbag_depth"]
    d = (g["width"] - b) / 2.0
    dw = (g["pitch"] - a - g["groove_width"]) / 2.0
    face = np.minimum(g["bottom"], g["height"] - g["bottom"] - H)   # the thinner face restrains the wall edge
    shear = law.shear_modulus
    plate = shear * dw ** 3 / 3.0                       # D = E t^3 / 12 (1 - nu^2) with E = 3 G, nu = 1/2

    # Mean deflection coefficient of a strip with rotational edge springs beta = k_r s / D (1/720 clamped, 1/120 pinned).
    def coefficient(beta):
        return 1.0 / 120.0 - beta / (144.0 * (2.0 + beta))

    beta_b = 2.0 * (d / dw) ** 3 * b / a               # sidewalls span a between two walls: k_r = 2 D_side / a
    beta_h = 2.0 * (face / dw) ** 3 * H / a
    k_lin = plate / (coefficient(beta_b) * b ** 4) + plate / (coefficient(beta_h) * H ** 4)
    span = (1.0 / b ** 4 + 1.0 / H ** 4) ** -0.25
    p = np.abs(np.asarray(p, dtype=float))
    shape = np.broadcast(p, k_lin).shape

    def residual(w):
        peak = 1.5 * w
        lam = 1.0 + (8.0 / 3.0) * (peak / span) ** 2
        return k_lin * w + k_membrane * 8.0 * dw * law.plane_strain(lam) * peak / span ** 2 - p

    return _bisect(residual, np.zeros(shape), np.zeros(shape) + span)


def bending_angle(g: dict, p, law, cal: Calibration = DEFAULT_CALIBRATION):
    """Quasi-static bending angle (rad) of the finger(s) at gauge pressure p (Pa); broadcasts designs x pressures."""
    p = np.asarray(p, dtype=float)
    moment, e = drive_moment(g, p)
    theta_s = section_rotation(g, moment, law, cal.k_face)
    theta_w = np.sign(p) * wall_rotation(g, p, law, cal.k_membrane, e)
    return g["n_airbags"] * (cal.k_section * theta_s + cal.k_wall * theta_w)


def wall_rotation(g: dict, p, law, k_membrane, e):
    """Wedge opening (rad) of the two bulging end walls at pressure p (Pa gauge) with lever e (m): same volume, 2 w b H
    = b H e theta.
    """
    return 2.0 * wall_bulge(g, p, law, k_membrane) / e


def groove_gap(g: dict, p, law, cal: Calibration = DEFAULT_CALIBRATION):
    """Smallest gap (m) between the facing walls of a groove at gauge pressure p (Pa): the groove width, opened by the
    bending (the two walls turn about the groove bottom by the angle per airbag, at the airbag's mid-depth) and
    closed by both walls' peak bulge (k_contact scales the plate model's peak; fitted on the FE).
    """
    theta = bending_angle(g, p, law, cal) / g["n_airbags"]
    lever = np.maximum(g["bottom"] + g["airbag_depth"] / 2.0 - (g["height"] - g["groove_depth"]), 0.0)
    peak = 1.5 * wall_bulge(g, p, law, cal.k_membrane)
    return g["groove_width"] + theta * lever - 2.0 * cal.k_contact * peak


def tip_contact_angle(g: dict):
    """Angle (rad) at which the curling tip reaches the base: a uniform curl closes when the finger's height spans the
    rest of the turn, theta = 2 pi / (1 + height / L).
    """
    length = 2.0 * g["end_length"] + (g["n_airbags"] - 1.0) * g["pitch"] + g["airbag_width"]
    return 2.0 * np.pi / (1.0 + g["height"] / length)


def contact_pressure(g: dict, law, cal: Calibration = DEFAULT_CALIBRATION, p_max: float = 1e6):
    """Gauge pressure (Pa) of the first self-contact (groove walls touching or the tip on the base), searched up to
    p_max (Pa); inf where none below p_max. Vectorised over designs.
    """
    tip = tip_contact_angle(g)
    shape = np.shape(g["width"])

    def touching(p):
        return (groove_gap(g, p, law, cal) <= 0.0) | (bending_angle(g, p, law, cal) >= tip)

    hi = np.full(shape, float(p_max))
    none = ~touching(hi)
    pc = _bisect(lambda p: touching(p).astype(float) - 0.5, np.zeros(shape), hi, iterations=40)
    return np.where(none, np.inf, pc)


def bounded_angle(g: dict, p, law, cal: Calibration = DEFAULT_CALIBRATION):
    """Bending angle (rad) at gauge pressure p (Pa), bounded by self-contact: beyond the contact pressure the finger
    holds the angle it had there. Returns (angle, bounded) with bounded True where the bound applies.
    """
    p = np.asarray(p, dtype=float)
    pc = contact_pressure(g, law, cal)
    bounded = p > pc
    angle = bending_angle(g, np.where(bounded, np.minimum(pc, p), p), law, cal)
    return angle, bounded


def angle_of(geom: FingerGeometry, p, law, cal: Calibration = DEFAULT_CALIBRATION):
    """Angle (rad) of one FingerGeometry at gauge pressures p (Pa), held at the self-contact angle past contact."""
    g = {k: v[0] for k, v in geometry_arrays(geom).items()}
    return bounded_angle(g, p, law, cal)[0]


def volume_per_radian(geom: FingerGeometry) -> float:
    """Chamber volume gain per radian of finger bending (m^3/rad): a wedge opening of the n airbags (virtual work)."""
    g = {k: v[0] for k, v in geometry_arrays(geom).items()}
    _, e = drive_moment(g, 1.0)
    return float((geom.airbag_length * geom.airbag_depth - geom.passage_area) * e)


def blocked_force(geom: FingerGeometry, p: float, law, cal: Calibration = DEFAULT_CALIBRATION, at=None) -> float:
    """Blocked force (N) at gauge pressure p (Pa) with the finger held straight by a support at distance `at` (m) from
    the base (the tip when None).
    """
    g = {k: v[0] for k, v in geometry_arrays(geom).items()}
    s = geom.length if at is None else float(at)
    lever = np.clip(s - geom.airbag_positions(), 0.0, None)
    moment, e = drive_moment(g, p)
    theta_w = wall_rotation(g, p, law, cal.k_membrane, e)
    if p <= 0 or not np.any(lever > 0):
        return 0.0

    # Straight finger at the support: sum over airbags of rotation * lever = 0 (small-slope compatibility).
    def tip_slope(force):
        theta_s = section_rotation(g, moment - force * lever, law, cal.k_face)
        return float(np.sum((cal.k_section * theta_s + cal.k_wall * theta_w) * lever))

    lo, hi = 0.0, max(float(moment) / float(lever[lever > 0].min()), 1e-9) * 4.0
    while tip_slope(hi) > 0:
        hi *= 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if tip_slope(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def equivalent_bending_stiffness(geom: FingerGeometry, law, cal: Calibration = DEFAULT_CALIBRATION,
                                 p_ref: float = 2000.0) -> float:
    """Small-signal bending stiffness EI (N m^2) of an equivalent uniform beam of the finger's length, taken at gauge
    pressure p_ref (Pa).
    """
    g = {k: v[0] for k, v in geometry_arrays(geom).items()}
    moment, _ = drive_moment(g, p_ref)
    theta = float(angle_of(geom, p_ref, law, cal))
    return float(moment) * geom.length / max(theta, 1e-12)
