"""Hyperelastic materials: constitutive laws and fits from tensile tests."""
from .laws import LAWS, MooneyRivlin, NeoHookean, Ogden, Yeoh, law_from_dict, law_to_dict, paper_silicone

__all__ = ["LAWS", "MooneyRivlin", "NeoHookean", "Ogden", "Yeoh", "law_from_dict", "law_to_dict", "paper_silicone"]
