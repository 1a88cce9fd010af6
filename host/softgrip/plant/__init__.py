"""Simulated plant of the soft gripper: finger mechanics, pneumatics, sensors, faults and effects.

    from softgrip.plant import PlantConfig, Plant
"""
from .config import PlantConfig
from .effects import Override
from .geometry import FingerGeometry, final_design, initial_design
from .plant import Plant, PlantOutput

__all__ = ["FingerGeometry", "Override", "Plant", "PlantConfig", "PlantOutput", "final_design", "initial_design"]
