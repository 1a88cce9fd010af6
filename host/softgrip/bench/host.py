"""Host decode rate: bytes of four-channel telemetry -> Telemetry objects, against the generic decoder."""
from __future__ import annotations

import random
import time

from .. import protocol as P
from ..protocol.telemetry import TelemetryDecoder
from . import Figure

TARGET = 100_000   # frames/s the host decodes at least (a 500 Hz board uses 0.5 % of it)


def _stream(frames: int, channels: int = 4) -> bytes:
    rng = random.Random(3)
    out = bytearray()
    for i in range(frames):
        payload = P.encode_payload(
            "TELEMETRY", counter=i & 0xFFFF, time=i * 0.002, flags=1, faults=0, supply=4e5, rx_errors=0,
            pressure=[rng.uniform(0, 6e5) for _ in range(channels)], setpoint=[5e4] * channels,
            duty=[rng.random() for _ in range(channels)], mode_fault=[3 << 5] * channels)
        out += P.encode_frame(i, P.MESSAGES["TELEMETRY"].id, payload)
    return bytes(out)


def _fast(data: bytes, chunk: int) -> int:
    dec, tdec = P.FrameDecoder(), TelemetryDecoder()
    n = 0
    for k in range(0, len(data), chunk):
        for fr in dec.feed(data[k:k + chunk]):
            tdec.decode(fr.payload)
            n += 1
    return n


def _generic(data: bytes, chunk: int) -> int:
    # Baseline: the schema-driven decode_payload path (dicts and numpy arrays per frame).
    dec = P.FrameDecoder()
    n = 0
    for k in range(0, len(data), chunk):
        for fr in dec.feed(data[k:k + chunk]):
            P.decode_payload(fr.msg_id, fr.payload)
            n += 1
    return n


def _rate(fn, data, chunk, repeats=3) -> float:
    best = float("inf")
    n = 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        n = fn(data, chunk)
        best = min(best, time.perf_counter() - t0)
    return n / best


def run() -> list[Figure]:
    """Figures of the host: telemetry decode rate (frames/s) of the fast decoder against the generic codec in the same
    run and against the link's frame rate.
    """
    frames = 100_000
    data = _stream(frames)
    chunk = 4096                      # what a reader gets from the OS per read at full link rate
    fast = _rate(_fast, data, chunk)
    generic = _rate(_generic, data[: len(data) // 5], chunk)
    link = 250000 / 10 / (len(data) / frames)
    return [
        Figure("host telemetry decode", fast, "frames/s", f">= {TARGET}", fast >= TARGET,
               baseline=f"generic decode_payload {generic:,.0f} frames/s ({fast / generic:.1f}x)",
               note=f"{fast / link:.0f}x the 250000 Bd link's {link:.0f} frames/s"),
    ]
