#include "crc16.h"

namespace crc16 {

// Folds one byte into a running CRC (bitwise; small in flash, ~100 cycles per byte on AVR).
uint16_t update(uint16_t crc, uint8_t byte) {
  crc ^= (uint16_t)byte << 8;
  for (uint8_t i = 0; i < 8; ++i) crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x1021) : (uint16_t)(crc << 1);
  return crc;
}

// CRC of n bytes, continuing from crc.
uint16_t compute(const uint8_t* data, uint16_t n, uint16_t crc) {
  while (n--) crc = update(crc, *data++);
  return crc;
}

}  // namespace crc16
