#include "crc16.h"

#include "generated/protocol.h"  // SG_FLASH

namespace crc16 {

// 4, 16, 64 and 256 consecutive table entries from i, high or low byte (F = hi or lo).
#define SG_CRC_4(F, i) F(i), F(i + 1), F(i + 2), F(i + 3)
#define SG_CRC_16(F, i) SG_CRC_4(F, i), SG_CRC_4(F, i + 4), SG_CRC_4(F, i + 8), SG_CRC_4(F, i + 12)
#define SG_CRC_64(F, i) SG_CRC_16(F, i), SG_CRC_16(F, i + 16), SG_CRC_16(F, i + 32), SG_CRC_16(F, i + 48)
#define SG_CRC_256(F) SG_CRC_64(F, 0), SG_CRC_64(F, 64), SG_CRC_64(F, 128), SG_CRC_64(F, 192)
#define SG_CRC_HI(i) (uint8_t)(entry((uint8_t)(i)) >> 8)
#define SG_CRC_LO(i) (uint8_t)entry((uint8_t)(i))

extern const uint8_t TABLE_HI[256] SG_FLASH = {SG_CRC_256(SG_CRC_HI)};
extern const uint8_t TABLE_LO[256] SG_FLASH = {SG_CRC_256(SG_CRC_LO)};
static_assert(entry(1) == POLY && entry(0x80) == 0x9188, "entry(i): the register i << 8 after eight bit steps");

// CRC of n bytes, continuing from crc.
uint16_t compute(const uint8_t* data, uint16_t n, uint16_t crc) {
  while (n--) crc = update(crc, *data++);
  return crc;
}

}  // namespace crc16
