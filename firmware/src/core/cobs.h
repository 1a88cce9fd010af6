// Consistent Overhead Byte Stuffing: removes every 0x00 from a block so 0x00 can delimit frames.
#pragma once
#include <stdint.h>

namespace cobs {
// Encoded size of n input bytes (n <= 253: one code byte of overhead).
constexpr uint8_t encoded_size(uint8_t n) { return (uint8_t)(n + 1 + n / 254); }
// Encodes n bytes (n <= 253) of in into out (room for encoded_size(n)); returns the encoded length.
uint8_t encode(const uint8_t* in, uint8_t n, uint8_t* out);
// Decodes n encoded bytes (no delimiter) into out (may equal in); returns the length or -1 when malformed.
int16_t decode(const uint8_t* in, uint8_t n, uint8_t* out);
}  // namespace cobs
