"""Finger geometry of the multi-airbag finger (seed sections 2.1 and 2.3), SI units (m).

Vertical layout of a chamber segment, from the gripping (strain-limiting) side up:
bottom layer `bottom` | airbag of depth H | top face = height - bottom - H.
Across the width: sidewall d | airbag length b | sidewall d, so W = b + 2 d (seed Eq. 15).
Grooves (width g, depth groove_depth) are cut from the top face between neighbouring airbags across the whole
width; the air passage (a square of side sqrt(passage_area)) runs along the finger's centre line on top of the
strain-limiting layer, from the fixed end through every airbag. softgrip.plant.solid turns this into boxes.
Along the finger: end | n airbags of width a on a pitch x | end, L = 2 end + (n - 1) x + a
(checks with the final design: 2*14 + 7*12 + 3 = 115 mm). Between two airbags sit two walls
of thickness d_w and a groove of width g: x = a + 2 d_w + g.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace

import numpy as np

MM = 1e-3


@dataclass(frozen=True)
class FingerGeometry:
    """Dimensions of the multi-airbag finger, m (see the module docstring for the layout)."""
    width: float = 20 * MM          # W
    airbag_length: float = 14 * MM  # b (across the finger)
    airbag_width: float = 3 * MM    # a (along the finger)
    airbag_depth: float = 10 * MM   # H
    n_airbags: int = 8              # n
    pitch: float = 12 * MM          # x, airbag spacing centre to centre
    height: float = 14 * MM         # total finger height
    bottom: float = 2 * MM          # strain-limiting layer under the airbags
    groove_width: float = 3 * MM    # g
    groove_depth: float = 8 * MM    # groove cut from the top face down (seed 2.1 and 2.3 (7): 8 mm)
    end_length: float = 14 * MM     # each end (seed 2.3 (11))
    passage_area: float = 4 * MM * MM  # airflow passage cross-section (the "-4" of seed Eq. 21)

    @property
    def sidewall(self) -> float:
        """Sidewall thickness d = (W - b) / 2, m."""
        return (self.width - self.airbag_length) / 2.0

    @property
    def wall(self) -> float:
        """Wall thickness between an airbag and a groove, (x - a - g) / 2, m."""
        return (self.pitch - self.airbag_width - self.groove_width) / 2.0

    @property
    def top(self) -> float:
        """Height of the top face above the airbags, height - bottom - H, m."""
        return self.height - self.bottom - self.airbag_depth

    @property
    def passage_side(self) -> float:
        """Side of the square air passage, m."""
        return float(np.sqrt(self.passage_area))

    @property
    def length(self) -> float:
        """Finger length L = 2 end + (n - 1) x + a, m."""
        return 2.0 * self.end_length + (self.n_airbags - 1) * self.pitch + self.airbag_width

    @property
    def airbag_volume(self) -> float:
        """Volume of one airbag, b a H, m^3."""
        return self.airbag_length * self.airbag_width * self.airbag_depth

    def airbag_positions(self) -> np.ndarray:
        """Positions (m from the fixed end) of the airbag centres."""
        return self.end_length + self.airbag_width / 2.0 + self.pitch * np.arange(self.n_airbags)

    def check(self) -> "FingerGeometry":
        """Returns self; raises ValueError when the dimensions cannot be built (negative walls, no top face...)."""
        problems = []
        for f in fields(self):
            if getattr(self, f.name) <= 0:
                problems.append(f"{f.name} must be positive")
        if self.sidewall <= 0:
            problems.append(f"sidewall (W - b)/2 = {self.sidewall / MM:.2f} mm must be positive")
        if self.wall <= 0:
            problems.append(f"wall between airbag and groove (x - a - g)/2 = {self.wall / MM:.2f} mm must be positive")
        if self.top <= 0:
            problems.append(f"top face height - bottom - H = {self.top / MM:.2f} mm must be positive")
        if self.passage_area >= self.airbag_length * self.airbag_depth:
            problems.append("passage area must be smaller than the airbag wall b*H")
        if self.groove_depth >= self.height - self.bottom - self.passage_side:
            problems.append(f"groove depth {self.groove_depth / MM:.2f} mm must leave the strain-limiting layer and "
                            f"the air passage ({(self.bottom + self.passage_side) / MM:.2f} mm) uncut")
        if problems:
            raise ValueError("; ".join(problems))
        return self

    def as_dict(self) -> dict:
        """The dimensions as a dict of field name to value (m, the airbag count as an int)."""
        return asdict(self)

    def with_(self, **changes) -> "FingerGeometry":
        """A copy with the given fields replaced (lengths in m)."""
        return replace(self, **changes)


def initial_design() -> FingerGeometry:
    """The simulation baseline of seed section 2.1: L 150, W 16, height 12, n 13, b 10, a 3, H 10, x 10, groove 2 mm
    wide; the ends follow from L = 2 end + (n - 1) x + a: end = 13.5 mm. The seed does not give the vertical split of
    the 2 mm left by height - H; this takes a 1 mm strain-limiting layer and a 1 mm top face.
    """
    return FingerGeometry(width=16 * MM, airbag_length=10 * MM, airbag_width=3 * MM, airbag_depth=10 * MM,
                          n_airbags=13, pitch=10 * MM, height=12 * MM, bottom=1 * MM, groove_width=2 * MM,
                          end_length=13.5 * MM)


def final_design() -> FingerGeometry:
    """The final design of seed section 2.3: 8 airbags, L 115, W 20, b 14, a 3, H 10, x 12, height 14, 2 mm end faces,
    groove 3 mm wide, ends 14 mm.
    """
    return FingerGeometry()
