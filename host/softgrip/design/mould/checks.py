"""Printability of a finger's mould: every problem found, as one line, before anything is built or written."""
from __future__ import annotations

import math

from ...plant.geometry import FingerGeometry
from ...plant.solid import FingerSolid, finger_solid
from .options import MM, MouldOptions


class MouldError(ValueError):
    """The design or the options cannot give a printable, castable mould. The message is one line."""


def _mm(v: float) -> str:
    return f"{v / MM:.2f} mm"


def checked_solid(geom: FingerGeometry) -> FingerSolid:
    """The finger solid of a design the mould can be made for; raises MouldError naming what the geometry cannot hold.
    """
    problems = []
    if geom.airbag_width >= geom.pitch:
        problems.append(f"airbag width a {_mm(geom.airbag_width)} must be smaller than the pitch x {_mm(geom.pitch)}")
    if geom.airbag_length >= geom.width:
        problems.append(f"airbag length b {_mm(geom.airbag_length)} must be smaller than the width W {_mm(geom.width)}")
    if problems:
        raise MouldError("impossible design: " + "; ".join(problems))
    try:
        return finger_solid(geom)
    except ValueError as exc:
        raise MouldError(f"impossible design: {exc}") from None


def port_axis(solid: FingerSolid, opts: MouldOptions) -> tuple[float, float, float]:
    """Where the tube socket sits: (axis height z, radius, depth from the inlet face), m, for a checked solid."""
    g = solid.geometry
    r = opts.tube_od / 2.0
    z_floor = g.bottom + max(opts.min_wall, g.passage_side / 2.0)
    depth = opts.port_depth if opts.port_depth is not None else g.end_length / 2.0
    return z_floor + r, r, depth


def check_printable(solid: FingerSolid, opts: MouldOptions) -> None:
    """Raises MouldError listing every wall, rib, core or hole that cannot be printed, cast or pulled."""
    g = solid.geometry
    problems = []
    for name in ("tube_od", "min_wall", "nozzle", "density", "shell", "rim", "bolt_d", "key_d", "key_h",
                 "pour_d", "vent_d", "guide", "head"):
        if not getattr(opts, name) > 0:
            problems.append(f"{name.replace('_', ' ')} must be positive")
    if opts.clearance < 0:
        problems.append("clearance must not be negative")
    if not 0.0 <= opts.draft_deg < 10.0:
        problems.append(f"draft {opts.draft_deg:g} deg must be in 0..10 deg (a negative draft locks the cores in)")
    if problems:
        raise MouldError("; ".join(problems))
    slope = math.tan(math.radians(opts.draft_deg))
    problems += _undercuts(solid)
    if g.groove_width < opts.nozzle:
        problems.append(f"groove width {_mm(g.groove_width)} is narrower than the nozzle {_mm(opts.nozzle)}: "
                        "its mould rib cannot be printed")
    # Printed features: cores, passage rib and groove ribs at their thin tips, the mould walls.
    core_tip = g.airbag_width - slope * g.airbag_depth
    rib_tip = g.groove_width - slope * g.groove_depth
    printed = [("airbag core tip (a less draft)", core_tip), ("air passage rib", g.passage_side),
               ("groove rib tip (groove width less draft)", rib_tip), ("mould shell", opts.shell)]
    # Silicone walls of the cast finger.
    half_a = 0.5 * slope * g.airbag_depth
    z_a = (g.bottom, g.bottom + g.airbag_depth)
    z_g = (g.height - g.groove_depth, g.height)
    lo, hi = max(z_a[0], z_g[0]), min(z_a[1], z_g[1])
    wall = g.wall
    if lo < hi:  # airbag and groove side by side: the wall between them at its thinnest height
        mid_a, mid_g = sum(z_a) / 2.0, sum(z_g) / 2.0
        wall = min(g.wall - slope * (mid_a - z) - slope * (z - mid_g) for z in (lo, hi))
    z_port, r, depth = port_axis(solid, opts)
    silicone = [("sidewall (W - b)/2", g.sidewall), ("wall between airbag and groove", wall),
                ("top face over the airbags", g.top), ("strain-limiting layer", g.bottom),
                ("floor of a groove over the air passage", g.height - g.groove_depth - g.bottom - g.passage_side),
                ("silicone under the tube socket", z_port - r - g.bottom),
                ("silicone over the tube socket", g.height - z_port - r),
                ("silicone beside the tube socket", g.width / 2.0 - r),
                ("inlet end between the tube socket and airbag 1", g.end_length - half_a - depth)]
    for what, t in printed:
        if t < opts.min_wall:
            problems.append(f"{what} {_mm(t)} is thinner than the printer's minimum wall {_mm(opts.min_wall)}")
    for what, t in silicone:
        if t < opts.min_wall:
            problems.append(f"{what} {_mm(t)} is thinner than the minimum wall {_mm(opts.min_wall)}")
    if z_port - r >= g.bottom + g.passage_side:
        problems.append(f"the tube socket (bottom {_mm(z_port - r - g.bottom)} over the base) misses the air passage "
                        f"({_mm(g.passage_side)} high): use a --min-wall below the passage side")
    if depth <= 0:
        problems.append("tube socket depth must be positive")
    if opts.rim < opts.bolt_d + 2 * opts.min_wall or opts.rim < opts.key_d + 2 * opts.clearance + 2 * opts.min_wall:
        problems.append(f"rim {_mm(opts.rim)} cannot hold a bolt hole {_mm(opts.bolt_d)} and a key {_mm(opts.key_d)} "
                        f"with {_mm(opts.min_wall)} walls")
    if opts.key_h + opts.clearance > g.height - g.bottom + opts.shell - opts.min_wall:
        problems.append(f"key height {_mm(opts.key_h)} does not fit in the body mould's rim")
    gap = g.pitch - g.airbag_width - 2 * half_a
    if g.n_airbags > 1 and min(opts.vent_d, gap - 2 * opts.min_wall) < opts.nozzle * 2:
        problems.append(f"the gap between airbag cores {_mm(gap)} leaves no room for a vent hole")
    if g.end_length - half_a < min(opts.pour_d, 2 * MM) + 2 * opts.min_wall:
        problems.append(f"the tip end {_mm(g.end_length)} leaves no room for the pour hole")
    if problems:
        raise MouldError("; ".join(problems))


# Cavities that no core pulled out of the open face (z = bottom) can form, and grooves no rib from the top can.
def _undercuts(solid: FingerSolid) -> list[str]:
    g = solid.geometry
    out = []
    for kind, boxes in (("airbag", solid.airbags), ("air passage segment", solid.passage)):
        for i, b in enumerate(boxes, 1):
            if abs(b.lo[2] - g.bottom) > 1e-9:
                out.append(f"{kind} {i} starts {_mm(b.lo[2] - g.bottom)} above the open face: its core cannot be "
                           "pulled (undercut)")
            elif b.hi[2] > g.height - 1e-9:
                out.append(f"{kind} {i} breaks through the top face")
    for i, b in enumerate(solid.grooves, 1):
        if abs(b.hi[2] - g.height) > 1e-9:
            out.append(f"groove {i} does not open on the top face: its rib cannot be pulled (undercut)")
    return out
