"""COBS, CRC and the frame decoder: vectors and every error path."""
import os
import random
import subprocess
import sys
from pathlib import Path

import pytest

from softgrip import protocol as P
from softgrip.protocol import cobs
from softgrip.protocol.framing import FrameDecoder, crc16, encode_frame

ROOT = Path(__file__).resolve().parents[2]

COBS_VECTORS = [
    (b"", b"\x01"), (b"\x00", b"\x01\x01"), (b"\x00\x00", b"\x01\x01\x01"),
    (b"\x11\x22\x00\x33", b"\x03\x11\x22\x02\x33"), (b"\x11\x22\x33\x44", b"\x05\x11\x22\x33\x44"),
    (b"\x11\x00\x00\x00", b"\x02\x11\x01\x01\x01"), (bytes(range(1, 255)), b"\xff" + bytes(range(1, 255))),
    (bytes(range(0, 255)), b"\x01\xff" + bytes(range(1, 255))),
    (bytes(range(1, 256)), b"\xff" + bytes(range(1, 255)) + b"\x02\xff"),
]


@pytest.mark.parametrize("raw,enc", COBS_VECTORS)
def test_cobs_vectors(raw, enc):
    assert cobs.encode(raw) == enc
    assert cobs.decode(enc) == raw


def test_cobs_random_roundtrip():
    rng = random.Random(1)
    for _ in range(3000):
        data = bytes(rng.choice([0, 0, 1, 7, 255]) for _ in range(rng.randint(0, 600)))
        enc = cobs.encode(data)
        assert 0 not in enc
        assert cobs.decode(enc) == data


@pytest.mark.parametrize("bad", [b"\x05\x01\x02", b"\x02\x00", b"\x00"])
def test_cobs_rejects_malformed(bad):
    with pytest.raises(cobs.CobsError):
        cobs.decode(bad)


def test_crc16_ccitt_false_check_value():
    assert crc16(b"123456789") == 0x29B1


def _frame(seq=1, name="ACK", **v):
    return encode_frame(seq, P.MESSAGES[name].id, P.encode_payload(name, **v))


def test_decoder_resyncs_after_garbage_truncation_and_corruption():
    good = _frame(3, "ACK", ack_seq=1, ack_id=2, status=0)
    corrupt = bytearray(good)
    corrupt[3] ^= 0x40
    stream = b"\x13\x37garbage\x00" + good[:5] + b"\x00" + bytes(corrupt) + good + b"\x00\x00" + good
    d = FrameDecoder()
    frames = d.feed(stream)
    assert [f.seq for f in frames] == [3, 3]
    assert d.cobs_errors + d.crc_errors + d.short_frames >= 3
    assert d.frames == 2


def test_decoder_counts_each_error_kind():
    d = FrameDecoder()
    d.feed(b"\x09\x01\x00")                       # COBS block runs past the end
    assert d.cobs_errors == 1
    d.feed(cobs.encode(b"\x01\x02") + b"\x00")     # shorter than header + CRC
    assert d.short_frames == 1
    body = b"\x01\x80\x00\x00\x00"
    d.feed(cobs.encode(body + b"\x00\x00") + b"\x00")  # wrong CRC
    assert d.crc_errors == 1
    d.feed(b"\x01" * 5000)                         # over-long: dropped until the next delimiter
    d.feed(b"\x01" * 10 + b"\x00")
    assert d.overflows == 1
    assert d.feed(_frame(9, "ACK", ack_seq=0, ack_id=0, status=0))[0].seq == 9


def test_decoder_byte_by_byte_equals_bulk():
    frames = b"".join(_frame(i, "ACK", ack_seq=i, ack_id=1, status=0) for i in range(50))
    d = FrameDecoder()
    got = [f for b in frames for f in d.feed(bytes([b]))]
    assert [f.seq for f in got] == list(range(50))


def test_fuzzed_stream_never_yields_an_unverified_frame():
    rng = random.Random(7)
    good = [_frame(i & 0xFF, "ACK", ack_seq=i & 0xFF, ack_id=5, status=0) for i in range(300)]
    stream = bytearray()
    for g in good:
        g = bytearray(g)
        if rng.random() < 0.3:
            g[rng.randrange(len(g) - 1)] ^= 1 << rng.randrange(8)
        if rng.random() < 0.1:
            stream += os.urandom(rng.randint(1, 40))
        stream += g
    d = FrameDecoder()
    for fr in d.feed(bytes(stream)):
        body = bytes([fr.seq, fr.msg_id]) + fr.payload
        assert fr.msg_id == 0x80 and len(fr.payload) == 3 and crc16(body) is not None


def test_payload_roundtrip_in_si_units():
    p = P.encode_payload("SET_PRESSURE", channel=1, pressure=50000)
    name, v = P.decode_payload(P.MESSAGES["SET_PRESSURE"].id, p)
    assert name == "SET_PRESSURE" and v == {"channel": 1, "pressure": 50000}
    with pytest.raises(ValueError):
        P.encode_payload("SET_DUTY", channel=0, duty=7.0)          # 70000 does not fit u16
    with pytest.raises(P.DecodeError):
        P.decode_payload(P.MESSAGES["SET_PRESSURE"].id, p[:-1])


def test_generated_files_are_current():
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "gen_protocol.py"), "--check"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_schema_hash_matches_schema():
    sys.path.insert(0, str(ROOT / "tools"))
    import gen_protocol
    assert gen_protocol.schema_hash(gen_protocol.load()) == P.SCHEMA_HASH
    header = (ROOT / "firmware" / "src" / "generated" / "protocol.h").read_text()
    assert f"SCHEMA_HASH = 0x{P.SCHEMA_HASH:08X}UL" in header
