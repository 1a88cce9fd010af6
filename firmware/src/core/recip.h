// Division-free scaled quotient for the control tick: mag * 2^16 / d for 16-bit mag and d (a table reciprocal and
// one Newton step; used once per trajectory segment).
#pragma once
#include <stdint.h>

namespace recip {

// mag * 2^16 / d for d in 1..65535 (d <= 1: mag * 2^16): never above the exact value, relative error below 2^-12.
uint32_t scaled(uint16_t mag, uint16_t d);

}  // namespace recip
