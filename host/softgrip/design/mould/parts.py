"""The mould of one finger, built from softgrip.plant.solid.finger_solid: every core, rib and cavity face is a
box of that solid (the drafted ones keep its mid-depth section and volume).

Assembled in the finger frame (x from the inlet end, y across, z up from the gripping face):
- body mould: a block over z = bottom .. height + shell whose cavity is the finger above the strain-limiting
  layer, open at z = bottom; the grooves stand in it as ribs from its floor (the finger's top face).
- core lid: a plate under z = bottom closing the body mould; the n airbag cores and the air-passage rib rise from
  it and come out through the open face. Registration keys on its rim, pour and vent holes through it.
- port pin: a rod of the tube's diameter through the body mould's inlet wall; it forms the tube socket, which
  meets the passage rib.
- tray: the strain-limiting base layer (W x L x bottom) with a guide wall above it that seats the cast body.
Bolt holes go through the body mould's rim and the lid.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from manifold3d import Manifold

from ...plant.geometry import FingerGeometry
from ...plant.solid import Box, FingerSolid
from .checks import check_printable, checked_solid, port_axis
from .options import MM, MouldOptions
from .shapes import box, draft_growth, drafted_box, rod_x, rod_z

EPS = 0.05 * MM  # how far a feature reaches into the part that carries it, so unions never meet face to face


@dataclass
class Part:
    """One printed part: file stem, title, its solid in the finger frame (m) and the transform onto the print bed."""
    name: str               # file stem
    title: str
    solid: Manifold         # assembled position, finger frame, m
    to_print: np.ndarray    # 4x4: finger frame -> print bed (z up, on z = 0)

    def printed(self) -> Manifold:
        """The part's solid placed on the print bed (z up, on z = 0), m."""
        return self.solid.transform(self.to_print[:3, :].tolist())


@dataclass
class Mould:
    """A design's mould: its parts in casting order, key, bolt, vent and pour positions (m), the tube socket, and the
    cast volumes.
    """
    geometry: FingerGeometry
    options: MouldOptions
    finger: FingerSolid
    parts: dict                              # name -> Part, in casting order
    keys: list = field(default_factory=list)     # (x, y) of each key axis, m
    bolts: list = field(default_factory=list)    # (x, y) of each bolt hole, m
    vents: list = field(default_factory=list)    # (x, y, diameter)
    pour: tuple = ()                             # (x, y, diameter)
    port: tuple = ()                             # (z of the axis, radius, depth) of the tube socket
    socket_solid: Manifold | None = None         # the tube socket inside the finger (x = 0 .. depth)
    _cache: dict = field(default_factory=dict, repr=False)

    def body_cavity(self) -> Manifold:
        """The cast finger body (m): the region over the base layer that the assembled body mould, lid and pin leave
        empty.
        """
        if "body" in self._cache:
            return self._cache["body"]
        g = self.geometry
        region = box((0.0, -g.width / 2, g.bottom), (g.length, g.width / 2, g.height))
        p = self.parts
        self._cache["body"] = region - Manifold.batch_boolean(
            [p["body_mould"].solid, p["core_lid"].solid, p["port_pin"].solid], _union())
        return self._cache["body"]

    def base_cavity(self) -> Manifold:
        """The cast base layer (m): the region under the body that the tray leaves empty."""
        g = self.geometry
        return box((0.0, -g.width / 2, 0.0), (g.length, g.width / 2, g.bottom)) - self.parts["tray"].solid

    def casting_volume(self) -> float:
        """The silicone the casting takes: body plus base layer (m^3)."""
        return self.body_cavity().volume() + self.base_cavity().volume()

    def passage_solid(self) -> Manifold:
        """The air passage of the finger solid as one solid, m (where the tube socket meets it, the pin forms it)."""
        return Manifold.batch_boolean([box(b.lo, b.hi) for b in self.finger.passage], _union())

    def cores(self) -> Manifold:
        """The cores the lid carries (airbags and passage rib, plate excluded), as one solid, m."""
        g, o = self.geometry, self.options
        above = box((-o.rim, -g.width / 2 - o.rim, g.bottom), (g.length + o.rim, g.width / 2 + o.rim, g.height))
        keys = Manifold.batch_boolean([rod_z(g.bottom - EPS, g.bottom + o.key_h, o.key_d, x, y) for x, y in self.keys],
                                      _union())
        return (self.parts["core_lid"].solid ^ above) - keys


def _union():
    from manifold3d import OpType
    return OpType.Add


def _translate(dx=0.0, dy=0.0, dz=0.0) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (dx, dy, dz)
    return t


def build_mould(geom: FingerGeometry, opts: MouldOptions | None = None) -> Mould:
    """Every part of the mould of a design; raises MouldError (one line) when it cannot be printed or cast."""
    opts = opts or MouldOptions()
    solid = checked_solid(geom)
    check_printable(solid, opts)
    return _build(solid, opts)


def _build(solid: FingerSolid, o: MouldOptions) -> Mould:
    g = solid.geometry
    slope = math.tan(math.radians(o.draft_deg))
    L, hw = g.length, g.width / 2.0
    x0, x1, y0, y1 = -o.rim, L + o.rim, -hw - o.rim, hw + o.rim
    y_rim = hw + o.rim / 2.0
    z_top = g.height + o.shell
    z_port, r, depth = port_axis(solid, o)

    keys = [(L / 4.0, y_rim), (3.0 * L / 4.0, y_rim), (L / 4.0, -y_rim)]  # asymmetric: the lid fits one way only
    bolts = [(x, s * y_rim) for x in (-o.rim / 2.0, L / 2.0, L + o.rim / 2.0) for s in (-1.0, 1.0)]
    bolt_cuts = Manifold.batch_boolean([rod_z(g.bottom - o.shell - 1 * MM, z_top + 1 * MM, o.bolt_d, x, y)
                                        for x, y in bolts], _union())

    # Body mould: block less the open cavity, plus the groove ribs, less sockets, bolt holes, pin hole.
    block = box((x0, y0, g.bottom), (x1, y1, z_top))
    cavity = box((0.0, -hw, g.bottom - 1 * MM), (L, hw, g.height))
    # Each rib reaches EPS into the side walls; its root face lies on the cavity floor.
    ribs = [drafted_box(Box((b.lo[0], b.lo[1] - EPS, b.lo[2]), (b.hi[0], b.hi[1] + EPS, b.hi[2])), slope,
                        root_low=False) for b in solid.grooves]
    sockets = [rod_z(g.bottom - 1 * MM, g.bottom + o.key_h + o.clearance, o.key_d + 2 * o.clearance, x, y)
               for x, y in keys]
    pin_hole = rod_x(x0 - 1 * MM, EPS, o.tube_od + 2 * o.clearance, 0.0, z_port)
    body = Manifold.batch_boolean([block - cavity] + ribs, _union())
    body = body - Manifold.batch_boolean(sockets + [pin_hole, bolt_cuts], _union())

    # Port pin: head outside the inlet wall, shaft through it to the socket depth.
    shaft = rod_x(x0 - o.head / 2.0, depth, o.tube_od, 0.0, z_port)
    head = rod_x(x0 - o.head, x0, o.tube_od + 4 * MM, 0.0, z_port)
    pin = shaft + head
    # Core lid: plate, drafted airbag cores, passage rib (less the pin where the socket meets it), keys; holes.
    plate = box((x0, y0, g.bottom - o.shell), (x1, y1, g.bottom))
    cores = [drafted_box(b, slope, root_low=True) for b in solid.airbags]
    rib = Manifold.batch_boolean([box((b.lo[0], b.lo[1], b.lo[2] - EPS), b.hi) for b in solid.passage], _union())
    rib = rib - shaft
    key_pins = [rod_z(g.bottom - EPS, g.bottom + o.key_h, o.key_d, x, y) for x, y in keys]
    lid = Manifold.batch_boolean([plate, rib] + cores + key_pins, _union())
    vents = _vents(solid, o, slope)
    pour_x = L - (g.end_length - draft_growth(solid.airbags[-1], slope)) / 2.0
    pour_d = min(o.pour_d, g.end_length - draft_growth(solid.airbags[-1], slope) - 2 * o.min_wall)
    holes = [rod_z(g.bottom - o.shell - 1 * MM, g.bottom + EPS, d, x, y) for x, y, d in vents]
    holes.append(rod_z(g.bottom - o.shell - 1 * MM, g.bottom + EPS, pour_d, pour_x, 0.0))
    lid = lid - Manifold.batch_boolean(holes + [bolt_cuts], _union())

    # Tray: floor and walls around the base layer and the guide height.
    guide = min(o.guide, (g.height - g.bottom) / 2.0)
    tray = box((-o.shell, -hw - o.shell, -o.shell), (L + o.shell, hw + o.shell, g.bottom + guide)) - \
        box((0.0, -hw, 0.0), (L, hw, g.bottom + guide + 1 * MM))

    flip = np.diag([1.0, -1.0, -1.0, 1.0])  # half turn about x: the body mould prints on its floor, ribs up
    body_print = _translate(dz=z_top) @ flip
    pin_print = np.array([[0.0, 0.0, -1.0, z_port], [0.0, 1.0, 0.0, 0.0], [1.0, 0.0, 0.0, o.rim + o.head],
                          [0.0, 0.0, 0.0, 1.0]])  # standing on its head
    parts = {
        "body_mould": Part("body_mould", "airbag-body mould", body, body_print),
        "core_lid": Part("core_lid", "core lid (airbag cores, passage rib)", lid, _translate(dz=o.shell - g.bottom)),
        "port_pin": Part("port_pin", f"tube port pin ({o.tube_od / MM:g} mm)", pin, pin_print),
        "tray": Part("tray", "base-layer tray", tray, _translate(dz=o.shell)),
    }
    socket = shaft ^ box((0.0, -hw, g.bottom), (depth, hw, g.height))
    return Mould(g, o, solid, parts, keys=keys, bolts=bolts, vents=vents,
                 pour=(pour_x, 0.0, pour_d), port=(z_port, r, depth), socket_solid=socket)


# Vent holes: either side of the passage rib over the inlet end and over every gap between airbag cores.
def _vents(solid: FingerSolid, o: MouldOptions, slope: float) -> list:
    g = solid.geometry
    y = 0.5 * (g.passage_side / 2.0 + g.width / 2.0)
    grow = draft_growth(solid.airbags[0], slope)
    gap = g.pitch - g.airbag_width - 2 * grow
    d = min(o.vent_d, gap - 2 * o.min_wall, g.width / 2.0 - g.passage_side / 2.0 - 2 * o.min_wall)
    xs = [0.5 * (g.end_length - grow)]
    xs += [0.5 * (a.hi[0] + b.lo[0]) for a, b in zip(solid.airbags[:-1], solid.airbags[1:])]
    return [(x, s * y, d) for x in xs for s in (-1.0, 1.0)]
