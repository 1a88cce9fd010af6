"""Rig presets for the emulated board: a plant config (TOML) plus the firmware settings that go with it."""
from __future__ import annotations

import tomllib
from pathlib import Path

from ...errors import SoftgripError

RIGS = Path(__file__).resolve().parent


# The plant config of rig `name` (e.g. "hold-pair"), loaded over the defaults.
def plant_config(name: str):
    from ...plant import PlantConfig
    path = RIGS / f"{name}.toml"
    if not path.exists():
        raise SoftgripError(f"no rig {name!r} in {RIGS}")
    return PlantConfig.load(str(path))


# The firmware settings of rig `name` as {setting: value}.
def settings(name: str) -> dict[str, float]:
    path = RIGS / f"{name}.settings.toml"
    if not path.exists():
        return {}
    with open(path, "rb") as f:
        return {k: float(v) for k, v in tomllib.load(f).items()}


# Writes settings into the board's RAM (every channel for per-channel settings).
def apply_settings(dev, values: dict[str, float]) -> None:
    from ... import protocol as P
    for name, value in values.items():
        if name not in P.SETTINGS:
            raise SoftgripError(f"unknown setting {name!r} in rig settings")
        if P.SETTINGS[name].per_channel:
            for ch in range(1, dev.channels + 1):
                dev.set_setting(name, value, ch)
        else:
            dev.set_setting(name, value)
