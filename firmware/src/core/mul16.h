// 16x16 -> 32-bit multiplies for the tick: the AVR build uses the hardware-MUL versions in avr/mul16.h (inline
// asm, which lives only under src/avr/); every other build the portable C below. Same results bit for bit.
#pragma once
#include <stdint.h>

#if defined(__AVR__)
#include "avr/mul16.h"
#else
namespace mul16 {
// a * b, both unsigned.
inline uint32_t uu(uint16_t a, uint16_t b) { return (uint32_t)a * b; }
// a * b for a 16-bit a and an 8-bit b.
inline uint32_t u8(uint16_t a, uint8_t b) { return (uint32_t)a * b; }
// a * b, a signed, b unsigned.
inline int32_t su(int16_t a, uint16_t b) { return (int32_t)a * b; }
}  // namespace mul16
#endif
