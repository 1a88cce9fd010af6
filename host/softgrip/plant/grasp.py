"""Grasp capacity: can n fingers at pressure p hold a mass m by friction?

Each finger presses with its blocked force at the contact point (the tip by default, seed Fig. 23's
beaker is held near the fingertips); friction mu on n contacts holds m when m g <= mu n F."""
from __future__ import annotations

from .geometry import FingerGeometry
from .mechanics import DEFAULT_CALIBRATION, blocked_force

G = 9.80665


def grasp_capacity(geom: FingerGeometry, p: float, law, fingers: int = 4, friction: float = 0.8,
                   contact_at: float | None = None, cal=DEFAULT_CALIBRATION) -> float:
    """Largest mass (kg) the grasp holds at pressure p (Pa gauge); contact_at is the contact point (m from the fixed
    end, the tip when None).
    """
    return friction * fingers * blocked_force(geom, p, law, cal, at=contact_at) / G


def holds(geom: FingerGeometry, p: float, mass: float, law, fingers: int = 4, friction: float = 0.8,
          contact_at: float | None = None) -> bool:
    """True when the grasp holds mass m (kg) at pressure p (Pa gauge)."""
    return mass <= grasp_capacity(geom, p, law, fingers, friction, contact_at)
