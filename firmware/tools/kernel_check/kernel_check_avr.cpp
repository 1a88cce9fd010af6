// AVR side of kernel_check: runs the hand-written kernels (pid::update_avr, sensors::filter_avr,
// valve::step_avr) and their C references (pid::update_c, sensors::filter_c, Driver::latch + advance_c) on the
// same pseudo-random and edge-case inputs and counts the cases whose results differ. Result for the runner:
// GPIOR1 = mismatches (saturated at 255), GPIOR2 = 0xA5 when done; the first PID mismatch's inputs are kept in
// `first_bad`.
#include <avr/io.h>
#include <string.h>

#include "core/pid.h"
#include "core/sensor_filter.h"
#include "core/valve_pwm.h"

namespace valve {
namespace detail {
Timing t;
uint16_t phase;
}  // namespace detail
// As valve_pwm.cpp (not linked in).
void Driver::latch(uint16_t duty) { on_ticks_ = on_ticks_fast(duty); }
// As valve_pwm.cpp.
void derive(Timing& t) {
  t.min8 = (uint8_t)(t.min_pulse > 255 ? 255 : t.min_pulse);
  t.hit8 = (uint8_t)(t.hit > 255 ? 255 : t.hit);
  t.hold8 = (uint8_t)(t.hit != 0 && t.hold_q < 256 ? t.hold_q : 0);
}
}  // namespace valve

// Inputs of one case.
struct Case {
  pid::Loop loop;
  uint16_t sp, y, zero;
  int16_t dy;
  uint8_t flags;
};

static uint32_t rng = 0x12345678UL;
volatile Case first_bad;
volatile uint32_t cases_run;

// xorshift32.
static uint32_t next() {
  rng ^= rng << 13;
  rng ^= rng >> 17;
  rng ^= rng << 5;
  return rng;
}

// A 16-bit value biased towards the edges (0, small, around the int16 limits) half of the time.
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

// An integrator value: mostly inside the output range, sometimes on or beyond its limits.
static int32_t pick_integral() {
  uint32_t r = next();
  switch (r & 3) {
    case 0: return (int32_t)((r >> 2) % (2UL * pid::FULL_Q + 1)) - pid::FULL_Q;
    case 1: return (r & 4) ? pid::FULL_Q : -pid::FULL_Q;
    case 2: return (int32_t)(next() >> 1) - 0x3FFFFFFFL;
    default: return (int32_t)((r >> 2) % (2UL * pid::FULL_Q + 1)) - pid::FULL_Q / 2;
  }
}

// A reading: mostly in range, sometimes beyond 1023 or at the rails.
static uint16_t pick_raw() {
  uint32_t r = next();
  switch (r & 7) {
    case 0: return (uint16_t)(r >> 16);
    case 1: return (uint16_t)((r >> 16) & 15);
    case 2: return (uint16_t)(1023 - ((r >> 16) & 15));
    default: return (uint16_t)((r >> 16) & 1023);
  }
}

// Filter cases: n sensors with random state, readings, alpha, limits; returns the mismatches.
static uint16_t check_filter() {
  uint16_t bad = 0;
  for (uint16_t k = 0; k < 20000; ++k) {
    sensors::detail::Hot a[5], b[5];
    uint16_t raw[5];
    uint8_t n = (uint8_t)(1 + (next() % 5));
    for (uint8_t i = 0; i < 5; ++i) {
      uint32_t r = next();
      a[i].y = (sensors::Filtered)(r & 0xFFFFFF);
      a[i].dy = (int16_t)next();
      uint32_t q = next();
      a[i].rail = (q & 3) == 0 ? (uint8_t)(q >> 8) : (q & 3) == 1 ? (uint8_t)(0x80 | ((q >> 8) & 0x7F)) : (uint8_t)((q >> 8) & 0x7F);
      b[i] = a[i];
      raw[i] = pick_raw();
    }
    uint32_t r = next();
    uint8_t alpha = (r & 3) == 0 ? 0 : (uint8_t)(r >> 8);
    bool prime = (r & 0x30000) == 0;
    uint16_t low = (uint16_t)((next() >> 16) % 1100), high = (uint16_t)((next() >> 16) % 1100);
    sensors::filter_avr(a, raw, n, alpha, prime, low, high);
    sensors::filter_c(b, raw, n, alpha, prime, low, high);
    if (memcmp(a, b, sizeof a) != 0) ++bad;
  }
  return bad;
}

// Coil state machine cases: random timing, phase, duty and coil state; returns the mismatches.
static uint16_t check_valve() {
  uint16_t bad = 0;
  for (uint16_t k = 0; k < 20000; ++k) {
    valve::Timing& t = valve::detail::t;
    uint32_t r = next();
    t.period = (uint16_t)(2 + (r % 1000));
    t.min_pulse = (uint16_t)((next() >> 8) % (t.period / 2 + 1));
    t.hit = (next() & 3) == 0 ? 0 : (uint16_t)((next() >> 8) % 300);
    t.hold_q = (uint16_t)(20 + (next() >> 8) % 260);
    t.scale = (uint16_t)(((uint32_t)t.period * 65536UL + 5000) / 10000);  // as configure()
    valve::derive(t);
    valve::detail::phase = (uint16_t)((next() >> 8) % t.period);
    uint32_t q = next();
    uint16_t duty = (q & 3) == 0 ? 0 : (q & 3) == 1 ? (uint16_t)(10000 + ((q >> 8) & 3)) : (q & 4) ? (uint16_t)(q >> 16) : (uint16_t)((q >> 8) % 10000);
    uint8_t raw[5];
    for (uint8_t i = 0; i < 5; ++i) raw[i] = (uint8_t)next();
    raw[3] &= 0x7F;  // since: 0..127
    raw[4] &= 1;     // on: a bool
    valve::Driver a, b;
    memcpy(&a, raw, sizeof a);
    memcpy(&b, raw, sizeof b);
    if ((next() & 7) == 0) valve::detail::phase = 0;  // a period start: the on-time is latched first
    bool ra = valve::step_avr(&a, duty);
    if (valve::detail::phase == 0) b.latch(duty);
    bool rb = b.advance_c(duty);
    if (ra != rb || memcmp(&a, &b, sizeof a) != 0) ++bad;
  }
  return bad;
}

// Runs every check and reports the mismatches through GPIOR1 / GPIOR2.
int main() {
  uint16_t bad = check_filter();
  bad = (uint16_t)(bad + check_valve());
  for (uint32_t n = 0; n < 30000; ++n) {
    Case c;
    for (uint8_t i = 0; i < 4; ++i) {
      uint32_t r = next();
      c.loop.gains.m[i] = (r & 3) == 0 ? 0 : (r & 4) ? (uint16_t)(r >> 16) : pick16();
      c.loop.gains.s[i] = (uint8_t)((r >> 8) & 3);
    }
    c.loop.integral = pick_integral();
    c.loop.out = 0;
    c.sp = pick16();
    c.y = pick16();
    c.zero = (next() & 1) ? pick16() : (uint16_t)(c.sp - (next() & 0xFF));
    c.dy = (int16_t)pick16();
    c.flags = (uint8_t)(next() & 3);
    pid::Loop a = c.loop, b = c.loop;
    a.zero = b.zero = c.zero;
    a.flags = b.flags = c.flags;
    pid::update_avr(&a, c.sp, c.y, c.dy);
    pid::update_c(b, c.sp, c.y, c.dy);
    if (a.integral != b.integral || a.out != b.out || a.flags != b.flags) {
      if (bad == 0) memcpy((void*)&first_bad, &c, sizeof c);
      ++bad;
    }
    cases_run = n + 1;
  }
  GPIOR1 = bad > 255 ? 255 : (uint8_t)bad;
  GPIOR2 = 0xA5;
  for (;;) {
  }
}
