"""One finite-element analysis of a finger design: load path to the target pressure, and what it gives —
the bending angle as the paper defines it (seed 2.2, Fig. 14: rotation of the tip's end face relative to the
fixed end, followed along the load path so it runs on past 180 degrees), the chamber volume and dV/dp, the
self-contact onsets (tip on the gripping face or the base, groove walls of neighbouring airbags touching)
and the tip blocked force.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from ...material.laws import paper_silicone
from ...plant.geometry import FingerGeometry
from ...plant.solid import finger_solid
from .mesh import finger_mesh
from .solver import ConvergenceError, FingerFE

DEFAULT_H = 2.0e-3         # m, default element size
COARSE_H = 3.0e-3          # m, the CI test's mesh
DEFAULT_KAPPA_RATIO = 1000.0


class FEInputError(ValueError):
    """A design or setting the FE model cannot analyse."""


@dataclass
class FEResult:
    pressure: list = field(default_factory=list)        # Pa, every converged load step (0 first)
    angle_deg: list = field(default_factory=list)       # bending angle at each step
    volume: list = field(default_factory=list)          # m^3, whole chamber (both halves)
    groove_gap: list = field(default_factory=list)      # m, smallest gap between facing groove walls
    tip_gap: list = field(default_factory=list)         # m, tip to the gripping face / the base (inf: far)
    iterations: list = field(default_factory=list)
    contact_pressure: float | None = None               # Pa, first self-contact (None: none on the path)
    contact_angle_deg: float | None = None
    contact_kind: str | None = None                     # "groove walls", "tip on gripping face", "tip on base"
    blocked_force: float | None = None                  # N, at the target pressure (whole finger)
    elements: int = 0
    dofs: int = 0
    element_size: float = 0.0
    seconds: float = 0.0
    stopped_at_contact: bool = False
    volume_control_from: float | None = None            # Pa, where the path switched to volume control
    limit_pressure: float | None = None                 # Pa, the pressure's maximum when the path passed one
    limit_angle_deg: float | None = None
    end: str = ""                                       # why the path ended

    @property
    def angle(self) -> float:
        return self.angle_deg[-1]

    # Angle (deg) at pressure p (Pa) by interpolation along the rising part of the load path (up to the
    # pressure's first maximum).
    def angle_at(self, p: float) -> float:
        n = int(np.argmax(np.diff(self.pressure) <= 0)) + 1 if np.any(np.diff(self.pressure) <= 0) else None
        return float(np.interp(p, self.pressure[:n], self.angle_deg[:n]))

    # dV/dp (m^3/Pa) at each step by finite differences along the path.
    def compliance(self) -> list:
        return [float(x) for x in np.gradient(self.volume, self.pressure)] if len(self.pressure) > 1 else [0.0]

    def as_dict(self) -> dict:
        d = asdict(self)
        d["tip_gap"] = [None if not math.isfinite(g) else g for g in self.tip_gap]
        d["dV_dp"] = self.compliance()
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "FEResult":
        d = dict(d)
        d.pop("dV_dp", None)
        d["tip_gap"] = [math.inf if g is None else g for g in d["tip_gap"]]
        return cls(**d)


def _end_face_rotation(fe: FingerFE, u) -> float:
    m = fe.mesh
    x0 = m.points[m.tip_nodes]
    x = fe.positions(u)[m.tip_nodes]
    a = np.linalg.lstsq(np.c_[np.ones(len(x0)), x0[:, 1], x0[:, 2]], x, rcond=None)[0]
    tz = a[2]                                       # where the face's material z-direction points now
    return math.atan2(tz[0], tz[2])                 # rotation about +y: bending toward the gripping face > 0


# Smallest signed gap (m) between the facing walls of any groove.
def _groove_gap(fe: FingerFE, u) -> float:
    x = fe.positions(u)
    best = math.inf
    for left, right, (al, ar) in fe.mesh.groove_pairs:
        axis = x[ar] - x[al]
        axis /= np.linalg.norm(axis)
        best = min(best, float(np.min((x[right] - x[left]) @ axis)))
    return best


# Smallest signed distance (m) of the tip block (symmetry-plane section) to the gripping face further back
# and to the base (the clamp block behind the fixed end, x <= 0, 0 <= z <= height); and which it is.
def _tip_gap(fe: FingerFE, u):
    m, g = fe.mesh, fe.mesh.solid.geometry
    x = fe.positions(u)
    tip = x[m.tip_block_profile()][:, [0, 2]]
    prof = m.gripping_profile()
    keep = m.points[prof, 0] <= g.length - g.end_length - g.pitch
    face = x[prof[keep]][:, [0, 2]]
    best, kind = math.inf, None
    a, b = face[:-1], face[1:]
    d = b - a
    ln = np.linalg.norm(d, axis=1)
    rel = tip[:, None, :] - a[None, :, :]
    s = np.einsum("psk,sk->ps", rel, d) / ln ** 2
    normal = np.stack([d[:, 1], -d[:, 0]], 1) / ln[:, None]      # outward (the reference -z side)
    dist = np.einsum("psk,sk->ps", rel, normal)
    ok = (s >= 0) & (s <= 1) & (dist > -g.height)
    if np.any(ok):
        best, kind = float(np.min(np.where(ok, dist, np.inf))), "tip on gripping face"
    inside = -np.minimum(np.minimum(-tip[:, 0], tip[:, 1]), g.height - tip[:, 1])
    outside = np.hypot(np.maximum(tip[:, 0], 0), np.maximum(np.maximum(tip[:, 1] - g.height, -tip[:, 1]), 0))
    base = np.where((tip[:, 0] <= 0) & (tip[:, 1] >= 0) & (tip[:, 1] <= g.height), inside, outside)
    if float(base.min()) < best:
        best, kind = float(base.min()), "tip on base"
    return best, kind


# Runs the load path to `pressure` (Pa) on the design; stop_at_contact ends it at the first self-contact.
def analyse(geom: FingerGeometry, pressure: float, law=None, h: float = DEFAULT_H,
            kappa_ratio: float = DEFAULT_KAPPA_RATIO, blocked: bool = True, stop_at_contact: bool = False,
            first_step: float = 1e3, max_step: float = 15e3, min_step: float = 50.0,
            control: str = "auto", max_volume_ratio: float = 20.0, max_volume_steps: int = 200,
            progress=None) -> tuple[FEResult, FingerFE, np.ndarray]:
    """control: "pressure" (load stepping on the pressure; a path that cannot go on raises ConvergenceError),
    "volume" (the cavity volume is the load parameter and the pressure an unknown from the start) or "auto"
    (pressure steps while they converge, then volume control on from the last converged state). Under volume
    control the path ends at the target pressure, at the first self-contact, at max_volume_ratio times the
    initial cavity volume or after max_volume_steps steps; res.end says which."""
    law = law or paper_silicone()
    if not pressure > 0:
        raise FEInputError("pressure must be positive")
    if control not in ("auto", "pressure", "volume"):
        raise FEInputError(f"control must be auto, pressure or volume, not {control!r}")
    try:
        solid = finger_solid(geom)
        mesh = finger_mesh(solid, h)
    except ValueError as exc:
        raise FEInputError(str(exc)) from None
    t0 = time.perf_counter()
    fe = FingerFE(mesh, law, kappa_ratio)
    res = FEResult(elements=len(mesh.cells), dofs=fe.ndof, element_size=h)
    u = np.zeros(fe.ndof)
    pe = np.zeros(len(mesh.cells))
    _, _, v0, _, _ = fe.residual(u, 0.0, pe, tangent=False)
    _record(res, fe, u, 0.0, v0, 0.0, 0)
    prev = None                                     # (u, pe, p) of the step before, for the secant predictor
    p, dp = 0.0, min(first_step, pressure)
    while control != "volume" and p < pressure * (1 - 1e-12):
        target = min(p + dp, pressure)
        if prev is not None:
            w = (target - p) / (p - prev[2])
            guess_u, guess_pe = u + w * (u - prev[0]), pe + w * (pe - prev[1])
        else:
            guess_u, guess_pe = u, pe
        try:
            new_u, new_pe, its = fe.newton(guess_u, guess_pe, target)
        except ConvergenceError:
            dp *= 0.5
            if dp < min_step:
                if control == "auto":
                    break
                raise ConvergenceError(f"load stepping failed at {p / 1e3:.2f} kPa (step below "
                                       f"{min_step / 1e3:.2f} kPa)") from None
            continue
        prev, u, pe, p = (u, pe, p), new_u, new_pe, target
        _, _, vol, _, _ = fe.residual(u, p, pe, tangent=False)
        _record(res, fe, u, p, vol, res.angle_deg[-1], its)
        if progress:
            progress(p, res.angle_deg[-1])
        dp = min(dp * (1.5 if its <= 8 else 1.0), max_step)
        if _contact(res) and stop_at_contact:
            res.stopped_at_contact = True
            break
    if res.stopped_at_contact:
        res.end = "self-contact"
    elif p >= pressure * (1 - 1e-12):
        res.end = "target pressure"
    else:
        res.volume_control_from = p
        u, pe = _volume_path(fe, res, u, pe, p, prev, pressure, max_volume_ratio, max_volume_steps, progress)
    _contact(res)
    if blocked and res.end == "target pressure":
        res.blocked_force = blocked_force(fe, pressure)
    res.seconds = time.perf_counter() - t0
    return res, fe, u


# The path under volume control from the converged state (u, pe, p) (prev: the state before, or None) until
# the pressure reaches `pressure`, a self-contact, max_volume_ratio times the initial cavity or max_steps;
# sets res.end and res.limit_pressure. Returns the last (u, pe).
def _volume_path(fe, res, u, pe, p, prev, pressure, max_volume_ratio, max_steps, progress):
    v0 = res.volume[0] / 2.0
    v = res.volume[-1] / 2.0
    prev = None if prev is None else (prev[0], prev[1], prev[2], res.volume[-2] / 2.0)
    dv = (v - prev[3]) if prev is not None else 2e-3 * v0
    dv_min, dv_max = 1e-6 * v0, 0.05 * v0
    for _ in range(max_steps):
        target = v + dv
        if prev is not None:
            w = dv / (v - prev[3])
            guess = (u + w * (u - prev[0]), pe + w * (pe - prev[1]), p + w * (p - prev[2]))
        else:
            guess = (u, pe, p)
        try:
            nu, npe, npr, its = fe.newton_volume(*guess, target)
        except ConvergenceError:
            dv *= 0.5
            if dv < dv_min:
                res.end = f"volume steps below {dv_min * 2e9:.3g} mm^3 at {p / 1e3:.2f} kPa"
                break
            continue
        if npr >= pressure and p < pressure:     # land on the target pressure (secant in the volume)
            for _ in range(6):
                f = (pressure - p) / (npr - p)
                target = v + f * (target - v)
                nu, npe, npr, its = fe.newton_volume(u + f * (nu - u), pe + f * (npe - pe), pressure, target)
                if abs(npr - pressure) <= 1e-6 * pressure:
                    break
        prev, u, pe, p, v = (u, pe, p, v), nu, npe, npr, target
        _record(res, fe, u, p, v, res.angle_deg[-1], its)
        if progress:
            progress(p, res.angle_deg[-1])
        if len(res.pressure) > 2 and res.pressure[-2] > max(res.pressure[-3], p) and res.limit_pressure is None:
            res.limit_pressure, res.limit_angle_deg = res.pressure[-2], res.angle_deg[-2]
        if res.groove_gap[-1] <= 0 or res.tip_gap[-1] <= 0:
            res.stopped_at_contact, res.end = True, "self-contact"
            break
        if p >= pressure * (1 - 1e-6):
            res.end = "target pressure"
            break
        if v >= max_volume_ratio * v0:
            res.end = f"cavity at {max_volume_ratio:g} times its initial volume"
            break
        if p <= 0:
            res.end = "pressure fell to zero"
            break
        dv = min(dv * (1.5 if its <= 8 else 1.0), dv_max)
    else:
        res.end = f"{max_steps} volume steps"
    return u, pe


def _record(res, fe, u, p, vol, last_deg, its):
    a = math.degrees(_end_face_rotation(fe, u))
    a += 360.0 * round((last_deg - a) / 360.0)      # follow the load path past +-180 degrees
    res.pressure.append(float(p))
    res.angle_deg.append(a)
    res.volume.append(2.0 * float(vol))
    res.groove_gap.append(_groove_gap(fe, u))
    gap, kind = _tip_gap(fe, u)
    res.tip_gap.append(gap)
    res._tip_kind = getattr(res, "_tip_kind", [])
    res._tip_kind.append(kind)
    res.iterations.append(int(its))


# Sets the first self-contact on the path (interpolated between load steps); True when there is one.
def _contact(res: FEResult) -> bool:
    for i in range(1, len(res.pressure)):
        for gaps, kind in ((res.groove_gap, "groove walls"), (res.tip_gap, None)):
            g0, g1 = gaps[i - 1], gaps[i]
            if g1 <= 0 < g0 or (g1 <= 0 and not math.isfinite(g0)):
                f = g0 / (g0 - g1) if math.isfinite(g0) else 1.0
                res.contact_pressure = res.pressure[i - 1] + f * (res.pressure[i] - res.pressure[i - 1])
                res.contact_angle_deg = res.angle_deg[i - 1] + f * (res.angle_deg[i] - res.angle_deg[i - 1])
                res.contact_kind = kind or res._tip_kind[i]
                return True
    return False


# Tip blocked force (N, whole finger): the tip's gripping edge held at z = 0 (a support under the tip),
# pressure ramped to p; the support's reaction.
def blocked_force(fe: FingerFE, p: float, steps: int = 4) -> float:
    m = fe.mesh
    edge = m.node_index[-1, :, 0]
    edge = edge[edge >= 0]
    held = 3 * edge + 2
    u = np.zeros(fe.ndof)
    pe = np.zeros(len(m.cells))
    for q in np.linspace(p / steps, p, steps):
        u, pe, _ = fe.newton(u, pe, q, extra_fixed=held)
    r, _, _, _, _ = fe.residual(u, p, pe, tangent=False)
    return float(2.0 * r[held].sum())
