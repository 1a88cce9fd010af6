// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor) == binascii.crc_hqx(data, 0xFFFF).
#pragma once
#include <stdint.h>

namespace crc16 {
constexpr uint16_t INIT = 0xFFFF;
// Folds one byte into a running CRC.
uint16_t update(uint16_t crc, uint8_t byte);
// CRC of n bytes, continuing from crc.
uint16_t compute(const uint8_t* data, uint16_t n, uint16_t crc = INIT);
}  // namespace crc16
