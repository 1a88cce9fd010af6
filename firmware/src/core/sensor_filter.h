// The sensor filter of the tick, for n sensors at once: raw 10-bit reading -> Q6 count -> first-order low-pass
// y += (x - y) * alpha in Q14 (alpha in Q8; 0 takes the reading as it is), and the rail counters.
#pragma once
#include <stdint.h>

#include "mul16.h"
#include "sensors.h"

namespace sensors {

constexpr uint8_t RAIL_HIGH = 0x80;  // rail counter: bit 7 = the reading is at the high rail

// One tick of sensors h[0..n-1] from readings raw[0..n-1] (alpha a; low/high: the rail thresholds, raw counts).
inline void filter(detail::Hot* h, const uint16_t* raw, uint8_t n, uint8_t a, uint16_t low, uint16_t high) {
  for (const uint16_t* end = raw + n; raw != end; ++raw, ++h) {
    uint16_t r16 = *raw;
    if (r16 > 1023) r16 = 1023;
    const uint16_t x = (uint16_t)(r16 << 6);
    Filtered v = h->y;
    const uint16_t old = (uint16_t)(v >> 8);
    if (a == 0) {
      v = (Filtered)((uint32_t)x << 8);
    } else if (x >= old) {
      v = (Filtered)(v + (Filtered)mul16::u8((uint16_t)(x - old), a));
    } else {
      v = (Filtered)(v - (Filtered)mul16::u8((uint16_t)(old - x), a));
    }
    h->y = v;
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

}  // namespace sensors
