// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor) == binascii.crc_hqx(data, 0xFFFF).
#pragma once
#include <stdint.h>

#include "flash_byte.h"

namespace crc16 {
constexpr uint16_t INIT = 0xFFFF;
constexpr uint16_t POLY = 0x1021;

// One step of the bitwise definition: the register shifted left one bit, the polynomial fed back on a carry.
constexpr uint16_t bit_step(uint16_t r) { return (uint16_t)((r & 0x8000) ? (r << 1) ^ POLY : r << 1); }
// The table entry of byte i: the register (i << 8) after eight bit steps (computed by the compiler).
constexpr uint16_t entry(uint8_t i) {
  return bit_step(bit_step(bit_step(bit_step(bit_step(bit_step(bit_step(bit_step((uint16_t)(i << 8)))))))));
}

// entry(i) >> 8 and entry(i) & 0xFF for every byte i, in flash (crc16.cpp fills them from entry()).
extern const uint8_t TABLE_HI[256];
extern const uint8_t TABLE_LO[256];

// A running CRC kept as its two bytes, so a step needs no 16-bit shift: crc << 8 ^ entry(crc >> 8 ^ byte) is
// hi = lo ^ entry_hi, lo = entry_lo, two table bytes (~12 cycles inline on the AVR).
struct Running {
  uint8_t hi, lo;
  // Starts from crc.
  explicit Running(uint16_t crc = INIT) : hi((uint8_t)(crc >> 8)), lo((uint8_t)crc) {}
  // Folds one byte in.
  __attribute__((always_inline)) void put(uint8_t byte) {
    uint8_t i = (uint8_t)(hi ^ byte);
    hi = (uint8_t)(lo ^ sg_flash_byte(&TABLE_HI[i]));
    lo = sg_flash_byte(&TABLE_LO[i]);
  }
  // The CRC so far.
  uint16_t value() const { return (uint16_t)((uint16_t)hi << 8 | lo); }
};

// Folds one byte into a running CRC.
__attribute__((always_inline)) inline uint16_t update(uint16_t crc, uint8_t byte) {
  Running r(crc);
  r.put(byte);
  return r.value();
}

// CRC of n bytes, continuing from crc.
uint16_t compute(const uint8_t* data, uint16_t n, uint16_t crc = INIT);
}  // namespace crc16
