"""Rig presets for the emulated board: a plant config (TOML) plus the firmware settings that go with it."""
from __future__ import annotations

from pathlib import Path

from ...errors import SoftgripError

RIGS = Path(__file__).resolve().parent


def plant_config(name: str):
    """The plant config of rig `name` (e.g. "hold-pair"), loaded over the defaults."""
    from ...plant import PlantConfig
    path = RIGS / f"{name}.toml"
    if not path.exists():
        raise SoftgripError(f"no rig {name!r} in {RIGS}")
    return PlantConfig.load(str(path))


def settings(name: str) -> dict:
    """The firmware settings of rig `name` as {setting: value} in SI units (softgrip.settings_file format); {} when it
    has none.
    """
    from ...settings_file import read_settings
    path = RIGS / f"{name}.settings.toml"
    return read_settings(path) if path.exists() else {}
