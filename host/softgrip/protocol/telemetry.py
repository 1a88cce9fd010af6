"""Telemetry frames: the hot path of the host, decoded without per-field dispatch."""
from __future__ import annotations

import struct

import numpy as np

from .codec import DecodeError
from .generated import MESSAGES, Mode

SPEC = MESSAGES["TELEMETRY"]
MSG_ID = SPEC.id
_SCALE = {f.name: f.scale for f in SPEC.fields + SPEC.channel_fields}
_P = _SCALE["pressure"]
_D = _SCALE["duty"]
_T = _SCALE["time"]
_S = _SCALE["supply"]
_NFIX = len(SPEC.fields)
_NCH = len(SPEC.channel_fields)
assert [f.name for f in SPEC.fields] == ["counter", "time", "flags", "faults", "supply", "rx_errors"]
assert [f.name for f in SPEC.channel_fields] == ["pressure", "setpoint", "duty", "mode_fault"]
_OPEN_LOOP = (int(Mode.DUTY), int(Mode.POT_DUTY))   # a 2/2 pair's exhaust follows the supply coil (drive.h)


class Telemetry:
    """One telemetry frame in SI units; per-channel values are numpy arrays built on first access."""

    __slots__ = ("counter", "time", "flags", "faults", "supply", "rx_errors", "raw", "received")

    def __init__(self, values: tuple, received: float = 0.0):
        self.counter, t, self.flags, self.faults, s, self.rx_errors = values[:_NFIX]
        self.time = t * _T
        self.supply = s * _S
        self.raw = values[_NFIX:]
        self.received = received

    @property
    def channels(self) -> int:
        """Number of channels in the frame."""
        return len(self.raw) // _NCH

    @property
    def pressure(self) -> np.ndarray:
        """Measured pressure of each channel, Pa gauge."""
        return np.array(self.raw[0::_NCH], dtype=float) * _P

    @property
    def setpoint(self) -> np.ndarray:
        """Pressure setpoint of each channel, Pa gauge."""
        return np.array(self.raw[1::_NCH], dtype=float) * _P

    @property
    def duty(self) -> np.ndarray:
        """Supply-valve duty of each channel, 0..1 (the frame's signed valve command where it is positive)."""
        return np.maximum(np.array(self.raw[2::_NCH], dtype=float), 0.0) * _D

    @property
    def exhaust_duty(self) -> np.ndarray:
        """Fraction (0..1) of the PWM period each channel's 2/2 exhaust valve is commanded open (meaningful on a board
        with exhaust valves): minus the negative valve command, or 1 - duty in the open-loop modes.
        """
        cmd = np.array(self.raw[2::_NCH], dtype=float) * _D
        open_loop = np.isin(self.mode, _OPEN_LOOP)
        return np.where(open_loop, 1.0 - np.maximum(cmd, 0.0), np.maximum(-cmd, 0.0))

    @property
    def mode(self) -> np.ndarray:
        """Control mode of each channel (softgrip.protocol.generated.Mode values)."""
        return np.array(self.raw[3::_NCH], dtype=np.int64) >> 5

    @property
    def channel_faults(self) -> np.ndarray:
        """Fault bits of each channel (the low 5 bits of mode_fault)."""
        return np.array(self.raw[3::_NCH], dtype=np.int64) & 0x1F

    def row(self) -> list:
        """The numbers of one log row (see softgrip.logs.columns), in column order, without the gap column; SI units (s,
        Pa gauge, duty 0..1).
        """
        r = self.raw
        out = [self.time, self.counter]
        for i in range(0, len(r), _NCH):
            mf = r[i + 3]
            out += (r[i] * _P, r[i + 1] * _P, max(r[i + 2], 0) * _D, mf >> 5, mf & 0x1F)
        out += (self.faults, self.flags, self.flags & 1, self.supply)
        return out

    def __repr__(self) -> str:
        kpa = ", ".join(f"{p / 1e3:.1f}" for p in self.pressure)
        return f"Telemetry(#{self.counter}, t={self.time:.6f} s, p=[{kpa}] kPa, faults=0x{self.faults:04X})"


class TelemetryDecoder:
    """Decodes telemetry payloads; one struct per channel count, cached."""

    def __init__(self):
        self._structs: dict[int, struct.Struct] = {}

    def decode(self, payload: bytes, received: float = 0.0) -> Telemetry:
        """Decodes one TELEMETRY payload into a Telemetry (SI units) received at `received` (host wall clock, s since
        the epoch); DecodeError when the length fits no channel count.
        """
        st = self._structs.get(len(payload))
        if st is None:
            extra = len(payload) - SPEC.fixed.size
            if extra < 0 or extra % SPEC.per_channel.size:
                raise DecodeError(f"TELEMETRY: payload of {len(payload)} bytes fits no channel count")
            n = extra // SPEC.per_channel.size
            st = struct.Struct(SPEC.fixed.format + SPEC.per_channel.format[1:] * n)
            self._structs[len(payload)] = st
        return Telemetry(st.unpack(payload), received)
