"""HIL, the link: identify and schema handshake through the pty with the auto-reset; bad frames at full rate."""
from __future__ import annotations

import random

import pytest
import serial

from hil import board, telemetry_after

from softgrip import protocol as P
from softgrip.client import Device
from softgrip.protocol.framing import FrameDecoder, encode_frame


@pytest.fixture(scope="module")
def avr_board():
    with board("avr") as (emu, dev):
        yield emu, dev


def test_identify_and_schema_through_the_pty_with_auto_reset(avr_board):
    emu, dev = avr_board
    ident = dev.identity
    assert ident.schema_hash == P.SCHEMA_HASH
    assert ident.protocol_version == P.PROTOCOL_VERSION
    assert ident.channels == emu.channels == 4
    assert ident.baud == 250000
    assert "EXTERNAL" in ident.reset_causes()          # the DTR auto-reset, not a power-on
    assert emu.stats().port_opens == 1


def test_a_second_opener_is_not_a_dtr_edge(avr_board):
    emu, dev = avr_board
    up_before = dev.status().uptime
    with serial.Serial(emu.port, 250000, timeout=0.2) as other:   # unmodified pyserial, as any tool would
        emu.wait_emulated(0.05)
        other.read(64)
    emu.wait_emulated(0.05)
    # the first opener still holds the port, so a second open is not a DTR edge: no reset
    assert emu.stats().port_opens == 1
    assert dev.status().uptime > up_before


# Bad frames, each closed by one delimiter: garbage, truncated, corrupted, bad CRC; none may verify.
def bad_frames(n: int, seed: int = 7) -> list[bytes]:
    rng = random.Random(seed)
    good = encode_frame(1, P.MESSAGES["SET_PRESSURE"].id, P.encode_payload("SET_PRESSURE", channel=0, pressure=90000))
    out = []
    for i in range(n):
        kind = i % 4
        if kind == 0:     # garbage without delimiters inside
            body = bytes(rng.randrange(1, 256) for _ in range(rng.randrange(3, 60)))
        elif kind == 1:   # truncated
            body = good[:rng.randrange(2, len(good) - 2)]
        elif kind == 2:   # one byte corrupted
            b = bytearray(good[:-1])
            j = rng.randrange(len(b))
            flipped = b[j] ^ (1 << rng.randrange(8))
            b[j] = flipped if flipped else b[j] ^ 0xFF or 0x7F   # never a delimiter inside the frame
            body = bytes(b)
        else:             # valid COBS, wrong CRC
            b = bytearray(good[:-1])
            b[-1] = b[-1] ^ 0x5A or 0x7F
            body = bytes(b)
        frame = body + b"\x00"
        dec = FrameDecoder()
        assert not dec.feed(frame), "a bad frame verified by chance: change the seed"
        out.append(frame)
    return out


def test_bad_frames_at_full_rate_change_nothing_and_are_counted(avr_board):
    emu, dev = avr_board
    dev.set_telemetry_rate(50)
    dev.set_pressure(2, 20000)
    before_tel = telemetry_after(emu, dev, 0.3)
    before = dev.status()
    frames = bad_frames(400)
    stream = b"".join(frames)
    dev.link.write(stream)                   # one burst: the emulator delivers it at the line rate
    emu.wait_emulated(len(stream) * 10 / 250000 + 0.2)
    after = dev.status()
    after_tel = telemetry_after(emu, dev, 0.05)
    # every bad frame counted exactly once (garbage longer than the parser's buffer counts as an overflow);
    # a byte lost in the receive path would merge two frames and miss the count
    kinds = ("rx_crc_errors", "rx_cobs_errors", "rx_length_errors", "rx_overflows")
    errors = lambda s: sum(s.counters[k] for k in kinds)  # noqa: E731
    assert errors(after) - errors(before) == len(frames)
    assert after.counters["rx_frames"] - before.counters["rx_frames"] == 1       # only our GET_STATUS
    assert after.faults == before.faults
    assert list(after_tel.mode) == list(before_tel.mode)
    assert list(after_tel.setpoint) == list(before_tel.setpoint)
    assert after_tel.setpoint[1] == pytest.approx(20000, abs=40)
    assert after_tel.setpoint[0] == 0                                  # the 90 kPa inside never acted
    assert emu.stats().rx_overruns == 0
    dev.set_telemetry_rate(0)


def test_valid_crc_but_unknown_id_or_bad_length_is_refused(avr_board):
    emu, dev = avr_board
    before = dev.status()
    dev.link.write(encode_frame(9, 0x7E, b"\x01\x02") + encode_frame(10, P.MESSAGES["SET_PRESSURE"].id, b"\x00\x01"))
    emu.wait_emulated(0.05)
    after = dev.status()
    assert after.counters["rx_unknown"] - before.counters["rx_unknown"] == 1
    assert after.counters["rx_length_errors"] - before.counters["rx_length_errors"] == 1
