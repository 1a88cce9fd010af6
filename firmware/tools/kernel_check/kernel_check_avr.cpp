// AVR side of kernel_check: runs the hand-written inline-assembly multiplies of avr/mul16.h (mul16::uu, u8, su:
// hardware MUL without a libgcc call) against the compiler's own C products on pseudo-random and edge-case
// operands and counts the cases whose results differ. Result for the runner: GPIOR1 = mismatches (saturated at
// 255), GPIOR0 = 0xA5 when done.
#include <avr/io.h>

#include "core/mul16.h"

static uint32_t rng = 0x12345678UL;
volatile uint32_t cases_run;

// xorshift32.
static uint32_t next() {
  rng ^= rng << 13;
  rng ^= rng >> 17;
  rng ^= rng << 5;
  return rng;
}

// A 16-bit value biased towards the edges (0, small, around the int16 limits, the top) half of the time.
static uint16_t pick16() {
  uint32_t r = next();
  switch (r & 7) {
    case 0: return 0;
    case 1: return (uint16_t)(r >> 16) & 0x1F;
    case 2: return (uint16_t)(0x8000u + ((r >> 16) & 7) - 4);
    case 3: return (uint16_t)(0xFFFFu - ((r >> 16) & 0x1F));
    default: return (uint16_t)(r >> 16);
  }
}

// The C products, kept out of line so the compiler cannot fold them with the inline versions.
__attribute__((noinline)) static uint32_t c_uu(uint16_t a, uint16_t b) { return (uint32_t)a * b; }
__attribute__((noinline)) static uint32_t c_u8(uint16_t a, uint8_t b) { return (uint32_t)a * b; }
__attribute__((noinline)) static int32_t c_su(int16_t a, uint16_t b) { return (int32_t)a * b; }

// Runs every case and reports the mismatches through GPIOR1 / GPIOR0.
int main() {
  uint16_t bad = 0;
  for (uint32_t n = 0; n < 100000; ++n) {
    volatile uint16_t a = pick16(), b = pick16();
    if (mul16::uu(a, b) != c_uu(a, b)) ++bad;
    if (mul16::u8(a, (uint8_t)b) != c_u8(a, (uint8_t)b)) ++bad;
    if (mul16::su((int16_t)a, b) != c_su((int16_t)a, b)) ++bad;
    cases_run = n + 1;
  }
  GPIOR1 = bad > 255 ? 255 : (uint8_t)bad;
  GPIOR0 = 0xA5;
  for (;;) {
  }
}
