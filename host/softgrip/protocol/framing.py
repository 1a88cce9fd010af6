"""Frames on the wire: COBS([seq][msg_id][payload][crc16 LE]) followed by a 0x00 delimiter."""
from __future__ import annotations

from binascii import crc_hqx
from typing import NamedTuple

from . import cobs
from .generated import MAX_PAYLOAD

HEADER = 2          # seq, msg_id
TRAILER = 2         # crc16
MAX_FRAME = HEADER + MAX_PAYLOAD + 8 * 7 + 48 + TRAILER  # generous: longest telemetry at 8 channels fits


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF), the checksum of every frame."""
    return crc_hqx(data, 0xFFFF)


class Frame(NamedTuple):
    """One verified frame: sequence number, message id and payload bytes (a tuple: cheap to make at 500 a second)."""
    seq: int
    msg_id: int
    payload: bytes


def encode_frame(seq: int, msg_id: int, payload: bytes = b"") -> bytes:
    """Builds the bytes of one frame, delimiter included."""
    body = bytes((seq & 0xFF, msg_id)) + payload
    crc = crc16(body)
    return cobs.encode(body + bytes((crc & 0xFF, crc >> 8))) + b"\x00"


class FrameDecoder:
    """Turns a byte stream into verified frames; after any error it resynchronises at the next 0x00."""

    def __init__(self, max_frame: int = MAX_FRAME):
        self.max_frame = max_frame
        self._buf = bytearray()
        self._overflowing = False
        self.frames = 0
        self.crc_errors = 0
        self.cobs_errors = 0
        self.short_frames = 0
        self.overflows = 0

    @property
    def errors(self) -> int:
        """Number of chunks dropped so far: CRC, COBS, short-frame and overflow errors together."""
        return self.crc_errors + self.cobs_errors + self.short_frames + self.overflows

    def feed(self, data: bytes) -> list[Frame]:
        """Feeds received bytes; returns the frames completed by them, in order."""
        if not data:
            return []
        self._buf += data
        if 0 not in data:
            if len(self._buf) > self.max_frame:
                self._buf.clear()
                if not self._overflowing:
                    self.overflows += 1
                self._overflowing = True
            return []
        *chunks, rest = self._buf.split(b"\x00")
        self._buf = bytearray(rest)
        out = []
        for chunk in chunks:
            if self._overflowing:        # tail of an over-long frame: drop it
                self._overflowing = False
                continue
            if not chunk:
                continue                 # empty frame: idle delimiter
            frame = self._decode(chunk)
            if frame is not None:
                out.append(frame)
        return out

    def _decode(self, chunk: bytes) -> Frame | None:
        # Verifies one delimited chunk; counts and drops it when it is not a valid frame.
        if len(chunk) > self.max_frame:
            self.overflows += 1
            return None
        try:
            raw = cobs.decode(chunk)
        except cobs.CobsError:
            self.cobs_errors += 1
            return None
        if len(raw) < HEADER + TRAILER:
            self.short_frames += 1
            return None
        if crc_hqx(raw[:-2], 0xFFFF) != raw[-2] | (raw[-1] << 8):
            self.crc_errors += 1
            return None
        self.frames += 1
        return Frame(raw[0], raw[1], raw[2:-2])
