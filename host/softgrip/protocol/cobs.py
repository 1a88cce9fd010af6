"""Consistent Overhead Byte Stuffing: frames contain no 0x00, so 0x00 delimits them."""
from __future__ import annotations


class CobsError(ValueError):
    """The bytes are not a valid COBS encoding."""


def encode(data: bytes) -> bytes:
    """Encodes data so that it contains no zero byte (the 0x00 delimiter is not added)."""
    out = bytearray(b"\x00")
    code_pos = 0
    code = 1
    n = len(data)
    for i, b in enumerate(data):
        if b:
            out.append(b)
            code += 1
            if code == 0xFF:
                out[code_pos] = code
                code = 1
                if i + 1 < n:
                    code_pos = len(out)
                    out.append(0)
                else:
                    return bytes(out)
        else:
            out[code_pos] = code
            code = 1
            code_pos = len(out)
            out.append(0)
    out[code_pos] = code
    return bytes(out)


def decode(data: bytes) -> bytes:
    """Decodes one COBS block sequence (without the delimiter); raises CobsError when malformed."""
    if 0 in data:
        raise CobsError("zero byte inside a COBS frame")
    n = len(data)
    # without a full block (code 0xFF) every code byte but the first stands for a zero: zero the codes in place
    buf = bytearray(data)
    i = 0
    while i < n:
        code = buf[i]
        if code == 0xFF:
            break
        buf[i] = 0
        i += code
    else:
        if i > n:
            raise CobsError("COBS block runs past the end of the frame")
        del buf[0]
        return bytes(buf)
    out = bytearray()
    i = 0
    while i < n:
        code = data[i]
        j = i + code
        if j > n:
            raise CobsError("COBS block runs past the end of the frame")
        out += data[i + 1:j]
        i = j
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)
