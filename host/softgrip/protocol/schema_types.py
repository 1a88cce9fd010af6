"""Types the generated protocol module is made of (hand-written, stable)."""
from __future__ import annotations

import struct
from dataclasses import dataclass, field

_CODES = {"u8": "B", "u16": "H", "u32": "I", "i16": "h", "i32": "i", "f32": "f"}


@dataclass(frozen=True)
class Field:
    """One wire field: name, integer type, scale (SI units per count) and unit."""
    name: str
    type: str
    scale: float = 1.0
    unit: str = ""

    @property
    def code(self) -> str:
        """The struct format character of the field's type."""
        return _CODES[self.type]


@dataclass(frozen=True)
class MessageSpec:
    """One message of the schema: its id, fixed fields, per-channel fields and packing structs."""
    name: str
    id: int
    fields: tuple[Field, ...]
    channel_fields: tuple[Field, ...] = ()
    doc: str = ""
    fixed: struct.Struct = field(init=False, repr=False, compare=False)
    per_channel: struct.Struct = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "fixed", struct.Struct("<" + "".join(f.code for f in self.fields)))
        object.__setattr__(self, "per_channel", struct.Struct("<" + "".join(f.code for f in self.channel_fields)))

    def length(self, channels: int = 0) -> int:
        """Payload length in bytes for the given number of channels."""
        return self.fixed.size + channels * self.per_channel.size


@dataclass(frozen=True)
class SettingSpec:
    """One device setting of the schema: id, whether it is per channel, SI unit, default and range."""
    name: str
    id: int
    per_channel: bool
    unit: str
    default: float
    min: float
    max: float
    doc: str
