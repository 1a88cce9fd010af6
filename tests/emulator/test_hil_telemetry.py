"""HIL, telemetry: four channels at >= 500 frames/s with zero frames lost.

The 10-emulated-minute run uses the native backend (the firmware core on the host, same protocol and line
rate): simavr runs at about 2-4x real time here, so 10 minutes would take the whole suite's budget. The avr
backend runs the same check for 20 emulated seconds on the real firmware binary.
"""
from __future__ import annotations

import pytest

from hil import board

RATE = 500


# Streams telemetry for `seconds` of emulated time; returns (frames, span s, counter gaps seen here).
def stream(emu, dev, seconds: float) -> tuple[int, float, int]:
    dev.set_pressure("all", 20e3)           # all four channels busy, as in use
    dev.set_telemetry_rate(RATE)
    emu.wait_emulated(0.2)
    dev.drain_telemetry()
    gaps_before = dev.gaps
    frames, first, last, last_counter, gaps = 0, None, None, None, 0
    end = emu.emulated_time + seconds
    while emu.emulated_time < end:
        emu.wait_emulated(min(1.0, end - emu.emulated_time))
        for t in dev.drain_telemetry():
            if last_counter is not None:
                gaps += (t.counter - last_counter - 1) & 0xFFFF
            last_counter = t.counter
            first = t.time if first is None else first
            last = t.time
            frames += 1
    assert dev.gaps == gaps_before + gaps
    return frames, (last - first), gaps


@pytest.mark.parametrize("backend, seconds, step_us", [("native", 600.0, 5000.0), ("avr", 20.0, 1000.0)])
def test_four_channel_telemetry_is_lossless_at_500_fps(backend, seconds, step_us):
    with board(backend, step_us=step_us) as (emu, dev):
        before = emu.stats()
        frames, span, gaps = stream(emu, dev, seconds)
        status = dev.status()
        stats = emu.stats()
    rate = (frames - 1) / span
    print(f"{backend}: {frames} frames over {span:.1f} emulated s = {rate:.1f} frames/s, {gaps} lost, "
          f"tx_dropped {status.counters['tx_dropped']}, {stats.speed:.1f}x real time")
    assert span >= seconds - 1.5
    assert rate >= RATE * 0.999            # the firmware's clock-divided schedule, within a frame per 2 s
    assert gaps == 0
    assert status.counters["tx_dropped"] == 0
    assert dev.decode_errors == 0
    assert stats.port_bytes_dropped == before.port_bytes_dropped   # the pty never had to drop a byte
