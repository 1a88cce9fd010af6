"""The finger as a solid: one box description of softgrip.plant.geometry.FingerGeometry that the finite-element
mesh, the mould generator and the volume checks all read (SI units, m).

Frame: x along the finger from the fixed (inlet) end, 0..L; y across the width, -W/2..W/2; z up from the
gripping face of the strain-limiting layer, 0..height. The silicone is the outer block less every cavity box
(airbags and air passage) and every groove box; boxes of one kind never overlap, and a passage box only spans
the walls between airbags (and the inlet end), so volumes add up exactly.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import FingerGeometry


@dataclass(frozen=True)
class Box:
    """An axis-aligned box given by its lower and upper corners (x, y, z), m."""
    lo: tuple  # (x, y, z) of the lower corner, m
    hi: tuple  # (x, y, z) of the upper corner, m

    @property
    def size(self) -> np.ndarray:
        """Edge lengths (x, y, z), m."""
        return np.subtract(self.hi, self.lo)

    @property
    def volume(self) -> float:
        """Volume, m^3."""
        return float(np.prod(self.size))

    @property
    def centre(self) -> np.ndarray:
        """Centre point (x, y, z), m."""
        return 0.5 * (np.add(self.lo, self.hi))


@dataclass(frozen=True)
class FingerSolid:
    """The finger as boxes: the outer block, the airbag and passage cavities and the grooves (m)."""
    geometry: FingerGeometry
    outer: Box            # the whole block before any cut
    airbags: tuple        # Box per airbag, fixed end first
    passage: tuple        # Box per passage segment: inlet end to airbag 1, then between airbags
    grooves: tuple        # Box per groove cut from the top face, between neighbouring airbags

    @property
    def cavities(self) -> tuple:
        """The air cavities: airbags, then passage segments."""
        return self.airbags + self.passage

    @property
    def cavity_volume(self) -> float:
        """Total air volume of the airbags and passage, m^3."""
        return sum(b.volume for b in self.cavities)

    @property
    def silicone_volume(self) -> float:
        """Silicone volume: the outer block less cavities and grooves, m^3."""
        return self.outer.volume - self.cavity_volume - sum(b.volume for b in self.grooves)

    def planes(self, axis: int) -> np.ndarray:
        """Grid lines (sorted unique coordinates, m) along axis 0, 1 or 2 where some box face lies."""
        coords = [self.outer.lo[axis], self.outer.hi[axis]]
        for b in self.cavities + self.grooves:
            coords += [b.lo[axis], b.hi[axis]]
        return np.unique(np.round(np.array(coords), 12))

    def contains(self, points) -> np.ndarray:
        """True where the points (N, 3), m, lie in the silicone (on a face counts as inside)."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        inside = _in_box(p, self.outer, closed=True)
        for b in self.cavities + self.grooves:
            inside &= ~_in_box(p, b, closed=False)
        return inside


def _in_box(p, box: Box, closed: bool) -> np.ndarray:
    lo, hi = np.asarray(box.lo), np.asarray(box.hi)
    if closed:
        return np.all((p >= lo - 1e-12) & (p <= hi + 1e-12), axis=1)
    return np.all((p > lo + 1e-12) & (p < hi - 1e-12), axis=1)


def finger_solid(geom: FingerGeometry) -> FingerSolid:
    """The solid of a geometry, checked first (FingerGeometry.check)."""
    g = geom.check()
    half_w, half_b, s = g.width / 2.0, g.airbag_length / 2.0, g.passage_side
    z0, z1 = g.bottom, g.bottom + g.airbag_depth
    starts = g.airbag_positions() - g.airbag_width / 2.0
    airbags = tuple(Box((float(x), -half_b, z0), (float(x + g.airbag_width), half_b, z1)) for x in starts)
    ends = [0.0] + [float(x + g.airbag_width) for x in starts[:-1]]
    passage = tuple(Box((e, -s / 2.0, z0), (float(x), s / 2.0, z0 + s)) for e, x in zip(ends, starts))
    grooves = tuple(Box((float(x + g.airbag_width + g.wall), -half_w, g.height - g.groove_depth),
                        (float(x + g.airbag_width + g.wall + g.groove_width), half_w, g.height))
                    for x in starts[:-1])
    outer = Box((0.0, -half_w, 0.0), (g.length, half_w, g.height))
    return FingerSolid(g, outer, airbags, passage, grooves)
