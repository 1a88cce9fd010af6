#include "recip.h"

#include "generated/protocol.h"

namespace recip {

// 2^15 / x for x at the middle of each of 128 bins of [0.5, 1) (generated once; see scaled()).
static const uint16_t TABLE[128] SG_FLASH = {
    65280, 64776, 64280, 63791, 63310, 62836, 62368, 61908,
    61455, 61008, 60567, 60133, 59705, 59283, 58867, 58457,
    58052, 57653, 57260, 56871, 56488, 56111, 55738, 55370,
    55007, 54648, 54295, 53946, 53601, 53261, 52924, 52593,
    52265, 51941, 51622, 51306, 50994, 50686, 50382, 50081,
    49784, 49490, 49200, 48913, 48629, 48349, 48072, 47798,
    47527, 47259, 46995, 46733, 46474, 46218, 45964, 45714,
    45466, 45221, 44979, 44739, 44501, 44267, 44034, 43804,
    43577, 43351, 43129, 42908, 42690, 42473, 42259, 42048,
    41838, 41630, 41425, 41221, 41020, 40820, 40622, 40427,
    40233, 40041, 39850, 39662, 39475, 39290, 39107, 38926,
    38746, 38568, 38391, 38216, 38043, 37871, 37701, 37532,
    37365, 37200, 37035, 36873, 36711, 36551, 36393, 36235,
    36080, 35925, 35772, 35620, 35469, 35320, 35172, 35025,
    34879, 34735, 34592, 34450, 34309, 34169, 34030, 33893,
    33756, 33621, 33487, 33354, 33222, 33091, 32961, 32832,
};

// mag * 2^16 / d: normalise d to n = d << s in [2^15, 2^16), i.e. x = n / 2^16 in [0.5, 1); y0 = 2^15 / x from
// the table (error < 2^-8), one Newton step y1 = y0 + y0 (1 - x y0) (error ~2^-15), lowered by 3 so it is never
// above 2^31 / n; then mag * y1 * 2^s / 2^15. 16x16 multiplies, byte shifts and at most 7 single-bit shifts.
uint32_t scaled(uint16_t mag, uint16_t d) {
  if (d <= 1) return (uint32_t)mag << 16;
  uint8_t s = 0;
  uint16_t n = d;
  if (!(n & 0xFF00)) n = (uint16_t)(n << 8), s = 8;
  while (!(n & 0x8000)) n = (uint16_t)(n << 1), ++s;
  uint16_t y0;
  sg_flash_read(&y0, &TABLE[(n >> 8) & 0x7F], sizeof y0);
  int32_t err = (int32_t)(0x80000000UL - (uint32_t)n * y0);        // (1 - x y0) in Q31, |err| < 2^24
  int16_t e16 = (int16_t)((err >> 8) >> 1);                         // Q22, |e16| <= 2^14
  int16_t corr = (int16_t)((int32_t)((int32_t)e16 * y0) >> 16) >> 6;  // y0 * err / 2^31
  int32_t y1 = (int32_t)y0 + corr - 3;
  if (y1 > 0xFFFF) y1 = 0xFFFF;
  if (y1 < 0) y1 = 0;
  uint32_t q = (uint32_t)mag * (uint16_t)y1;                         // mag * 2^16 / d = q * 2^s / 2^15
  uint8_t k = (uint8_t)(15 - s);
  if (k >= 8) q >>= 8, k = (uint8_t)(k - 8);
  while (k--) q >>= 1;
  return q;
}

}  // namespace recip
