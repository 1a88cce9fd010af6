#include "crc16.h"

namespace crc16 {

// Folds one byte into a running CRC: the eight shift-and-xor steps of poly 0x1021 folded into one, no table
// (x = the feedback byte, x ^ x >> 4 with its taps; crc << 8 ^ x << 12 ^ x << 5 ^ x written byte by byte, so
// the AVR needs no 16-bit shift loop: ~20 cycles a byte instead of ~100 bit by bit).
uint16_t update(uint16_t crc, uint8_t byte) {
  uint8_t x = (uint8_t)((crc >> 8) ^ byte);
  x ^= (uint8_t)(x >> 4);
  uint8_t hi = (uint8_t)((uint8_t)crc ^ (uint8_t)(x << 4) ^ (uint8_t)(x >> 3));
  uint8_t lo = (uint8_t)((uint8_t)(x << 5) ^ x);
  return (uint16_t)((uint16_t)hi << 8 | lo);
}

// CRC of n bytes, continuing from crc.
uint16_t compute(const uint8_t* data, uint16_t n, uint16_t crc) {
  while (n--) crc = update(crc, *data++);
  return crc;
}

}  // namespace crc16
