"""Blind validation truth for `softgrip diagnose`: rig logs with hidden effects, written from a physics description
and the log format alone (no code shared with the plant or the diagnosis). `generate(seed, out_dir, n_cases)`."""
from .generate import generate

__all__ = ["generate"]
