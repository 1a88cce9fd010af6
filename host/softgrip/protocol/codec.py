"""Messages <-> payloads, driven by the generated schema tables; values are SI on the Python side."""
from __future__ import annotations

import struct
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .generated import MESSAGES, MESSAGES_BY_ID
from .schema_types import MessageSpec


class DecodeError(ValueError):
    """A verified frame whose payload does not fit its message."""


@dataclass
class Message:
    """A decoded message: its name, sequence number and field values in SI units."""
    name: str
    seq: int
    fields: dict

    def __getitem__(self, key):
        return self.fields[key]


_INT_LIMITS = {"u8": (0, 0xFF), "u16": (0, 0xFFFF), "u32": (0, 0xFFFFFFFF),
               "i16": (-0x8000, 0x7FFF), "i32": (-0x80000000, 0x7FFFFFFF)}


def _raw(field, value):
    # Converts an SI value to the field's wire integer (or float), range-checked.
    if field.type == "f32":
        return float(value)
    raw = int(round(float(value) / field.scale)) if field.scale != 1.0 else int(value)
    lo, hi = _INT_LIMITS[field.type]
    if not lo <= raw <= hi:
        raise ValueError(f"{field.name}={value} does not fit {field.type} (scale {field.scale} {field.unit})")
    return raw


def encode_payload(name: str, **values) -> bytes:
    """Packs a message's payload from SI values (Pa, s, duty as a fraction); per-channel fields are given as lists."""
    spec = MESSAGES[name]
    out = spec.fixed.pack(*(_raw(f, values[f.name]) for f in spec.fields))
    if spec.channel_fields:
        columns = [values[f.name] for f in spec.channel_fields]
        for row in zip(*columns):
            out += spec.per_channel.pack(*(_raw(f, v) for f, v in zip(spec.channel_fields, row)))
    return out


@lru_cache(maxsize=64)
def _whole_struct(spec_id: int, channels: int) -> struct.Struct:
    spec = MESSAGES_BY_ID[spec_id]
    per = "".join(f.code for f in spec.channel_fields)
    return struct.Struct("<" + "".join(f.code for f in spec.fields) + per * channels)


def channels_in(spec: MessageSpec, length: int) -> int:
    """Number of channels a payload of this length (bytes) carries; DecodeError when it fits none."""
    if not spec.channel_fields:
        if length != spec.fixed.size:
            raise DecodeError(f"{spec.name}: payload of {length} bytes, expected {spec.fixed.size}")
        return 0
    extra = length - spec.fixed.size
    if extra < 0 or extra % spec.per_channel.size:
        raise DecodeError(f"{spec.name}: payload of {length} bytes fits no channel count")
    return extra // spec.per_channel.size


def decode_payload(msg_id: int, payload: bytes) -> tuple[str, dict]:
    """Decodes a payload into (message name, dict of SI values); per-channel fields are numpy arrays."""
    spec = MESSAGES_BY_ID.get(msg_id)
    if spec is None:
        raise DecodeError(f"unknown message id 0x{msg_id:02X}")
    n = channels_in(spec, len(payload))
    values = _whole_struct(spec.id, n).unpack(payload)
    out = {}
    k = len(spec.fields)
    for f, v in zip(spec.fields, values[:k]):
        out[f.name] = v * f.scale if f.scale != 1.0 else v
    if spec.channel_fields:
        m = len(spec.channel_fields)
        per = np.array(values[k:], dtype=float).reshape(n, m) if n else np.zeros((0, m))
        for j, f in enumerate(spec.channel_fields):
            col = per[:, j] * f.scale
            out[f.name] = col if f.scale != 1.0 else col.astype(np.int64)
    return spec.name, out
