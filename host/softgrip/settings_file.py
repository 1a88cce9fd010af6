"""Board settings as a TOML file: `name = value` (per-channel settings: one value for all, or a list)."""
from __future__ import annotations

import tomllib
from pathlib import Path

from . import protocol as P
from .errors import SoftgripError


def read_settings(path: str | Path) -> dict:
    """Reads and checks a settings file; returns {name: float | list[float]} in the settings' SI units."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except OSError as exc:
        raise SoftgripError(f"cannot read {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise SoftgripError(f"{path}: not valid TOML ({exc})") from None
    out = {}
    for name, value in doc.items():
        spec = P.SETTINGS.get(name)
        if spec is None:
            raise SoftgripError(f"{path}: unknown setting {name!r}")
        values = value if isinstance(value, list) else [value]
        if isinstance(value, list) and not spec.per_channel:
            raise SoftgripError(f"{path}: {name} is global; give one value")
        for v in values:
            if not isinstance(v, (int, float)) or not spec.min <= v <= spec.max:
                raise SoftgripError(f"{path}: {name} = {v!r} is outside {spec.min:g}..{spec.max:g} {spec.unit}")
        out[name] = [float(v) for v in value] if isinstance(value, list) else float(value)
    return out


def write_settings(path: str | Path, values: dict) -> None:
    """Writes every setting of the board (dev.settings()) as TOML in SI units, with units and meanings as comments."""
    lines = ["# softgrip board settings (SI units); `softgrip config load` applies this file"]
    for name, value in values.items():
        spec = P.SETTINGS[name]
        shown = "[" + ", ".join(repr(float(v)) for v in value) + "]" if isinstance(value, list) else repr(float(value))
        lines.append(f"{name} = {shown}  # {spec.unit}: {spec.doc}")
    Path(path).write_text("\n".join(lines) + "\n")


def apply_settings(dev, values: dict) -> None:
    """Applies settings (SI units) to an open device (a list value sets channel 1, 2, ... in order)."""
    for name, value in values.items():
        spec = P.SETTINGS[name]
        if not spec.per_channel:
            dev.set_setting(name, value)
            continue
        per = value if isinstance(value, list) else [value] * dev.channels
        if len(per) != dev.channels:
            raise SoftgripError(f"{name}: {len(per)} values for a board with {dev.channels} channels")
        for ch, v in enumerate(per, 1):
            dev.set_setting(name, v, ch)
