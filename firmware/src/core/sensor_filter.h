// The sensor filter of the tick, for n sensors at once: raw 10-bit reading -> Q6 count -> first-order low-pass
// y += (x - y) * alpha in Q14 (alpha in Q8; 0 takes the reading as it is), the change of the filtered count, and
// the rail counters. filter_c is the reference (the native builds run it); the AVR runs filter_avr
// (avr/sensor_filter.cpp), the same arithmetic hand-written, checked against filter_c by firmware/tools/kernel_check.
#pragma once
#include <stdint.h>

#include "config.h"

#include "mul16.h"
#include "sensors.h"

namespace sensors {

constexpr uint8_t RAIL_HIGH = 0x80;  // rail counter: bit 7 = the reading is at the high rail

// One tick of sensors h[0..n-1] from readings raw[0..n-1]; prime: first tick (no change reported).
inline void filter_c(detail::Hot* h, const uint16_t* raw, uint8_t n, uint8_t a, bool prime, uint16_t low,
                     uint16_t high) {
  for (uint8_t s = 0; s < n; ++s, ++h) {
    uint16_t r16 = raw[s];
    if (r16 > 1023) r16 = 1023;
    uint16_t x = (uint16_t)(((uint16_t)(uint8_t)(r16 >> 2) << 8) | (uint8_t)((uint8_t)r16 << 6));  // r16 << 6
    Filtered v = h->y;
    uint16_t old = (uint16_t)(v >> 8);
    if (a == 0) {
      v = (Filtered)((uint32_t)x << 8);
    } else if (x >= old) {
      v = (Filtered)(v + (Filtered)mul16::u8((uint16_t)(x - old), a));
    } else {
      v = (Filtered)(v - (Filtered)mul16::u8((uint16_t)(old - x), a));
    }
    h->y = v;
    h->dy = prime ? 0 : (int16_t)((uint16_t)(v >> 8) - old);
    uint8_t r = h->rail;
    if (r16 < low) {
      r = (r & RAIL_HIGH) ? 1 : (uint8_t)(r < 127 ? r + 1 : r);
    } else if (r16 > high) {
      r = (r & RAIL_HIGH) ? (uint8_t)(r < 255 ? r + 1 : r) : (uint8_t)(RAIL_HIGH | 1);
    } else {
      r = 0;
    }
    h->rail = r;
  }
}

#if SG_ASM_KERNELS
// filter_c hand-written for the AVR (n >= 1).
void filter_avr(detail::Hot* h, const uint16_t* raw, uint8_t n, uint8_t a, bool prime, uint16_t low, uint16_t high);
#endif

// One tick of the sensor filter (see filter_c).
__attribute__((always_inline)) inline void filter(detail::Hot* h, const uint16_t* raw, uint8_t n, uint8_t a,
                                                  bool prime, uint16_t low, uint16_t high) {
#if SG_ASM_KERNELS
  filter_avr(h, raw, n, a, prime, low, high);
#else
  filter_c(h, raw, n, a, prime, low, high);
#endif
}

}  // namespace sensors
