// AVR side of kernel_check: runs the hand-written kernels (pid::update_avr, sensors::filter_avr,
// channel::ramp_pid_avr, channel::trajectory_pid_avr, channel::drive_all_avr) and their C references
// (pid::update_c, sensors::filter_c, channel::ramp_c + update_c, channel::trajectory_pid_c, channel::drive_all_c)
// on the same pseudo-random and edge-case inputs and counts the cases whose results differ. Result for the runner:
// GPIOR1 = mismatches (saturated at 255), GPIOR2 = 0xA5 when done; the first PID mismatch's inputs are kept in
// `first_bad`.
#include <avr/io.h>
#include <string.h>

#include "core/drive.h"
#include "core/pid.h"
#include "core/ramp.h"
#include "core/trajectory_pid.h"
#include "core/sensor_filter.h"
#include "core/valve_pwm.h"

namespace valve {
namespace detail {
Timing t;
uint16_t phase;
}  // namespace detail
// As valve_pwm.cpp (not linked in).
void Driver::latch(uint16_t duty) { on_ticks_ = on_ticks_fast(duty); }
}  // namespace valve

static uint8_t slow_calls;  // trajectory_pid_slow calls (the boundary is not linked in: only counted)
namespace channel {
// Stands in for channel.cpp's slow path: counts the call.
void trajectory_pid_slow(State&, uint16_t, int16_t) { ++slow_calls; }
}  // namespace channel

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

// A controller with random gains and integrator.
static void pick_loop(pid::Loop& l) {
  for (uint8_t i = 0; i < 4; ++i) {
    uint32_t g = next();
    l.gains.m[i] = (g & 3) == 0 ? 0 : (g & 4) ? (uint16_t)(g >> 16) : pick16();
    l.gains.s[i] = (uint8_t)((g >> 8) & 3);
  }
  l.integral = pick_integral();
  l.flags = (uint8_t)(next() & 3);
}

// Rate-limited PID cases: random setpoint, step, target, limits, reading and controller; returns the mismatches.
static uint16_t check_ramp() {
  uint16_t bad = 0;
  for (uint16_t k = 0; k < 20000; ++k) {
    channel::State a;
    uint8_t* raw = (uint8_t*)&a;
    for (uint8_t i = 0; i < sizeof a; ++i) raw[i] = (uint8_t)next();
    uint32_t r = next();
    a.sp = (r & 3) == 0 ? (uint32_t)pick16() << 16 : (r & 3) == 1 ? ((uint32_t)pick16() << 16) | pick16() : next();
    a.target = (r & 0x30) == 0 ? (uint16_t)(a.sp >> 16) : pick16();
    uint32_t q = next();
    a.u.step = (q & 3) == 0 ? 1 : (q & 3) == 1 ? 0xFFFFFFFFUL - (q >> 28) : (q & 4) ? next() : (next() >> (q >> 27));
    a.zero = pick16();
    a.p_max = (q & 0x100) ? pick16() : (uint16_t)(a.zero + (pick16() & 0x3FF));
    pick_loop(a.pid);
    uint16_t y = pick16();
    int16_t dy = (int16_t)pick16();
    channel::State b = a;
    channel::ramp_pid_call(&a, y, dy);
    uint16_t sp = channel::ramp_c(b, y);
    pid::update_c(b.pid, sp, y, dy);
    if (memcmp(&a, &b, sizeof a) != 0) ++bad;
  }
  return bad;
}

// TRAJECTORY cases: random playback (inside a segment, at a boundary, done), limits, reading and controller;
// returns the mismatches (the state and whether the slow path was taken).
static uint16_t check_trajectory() {
  uint16_t bad = 0;
  for (uint16_t k = 0; k < 20000; ++k) {
    channel::State a;
    uint8_t* raw = (uint8_t*)&a;
    for (uint8_t i = 0; i < sizeof a; ++i) raw[i] = (uint8_t)next();
    uint32_t r = next();
    trajectory::Play& p = a.u.play;
    p.flags = (uint8_t)(r & 0x1F);
    p.cur = (r & 0x100) ? (uint8_t)(r >> 24) : (uint8_t)((r >> 9) & 1);
    for (uint8_t i = 0; i < 2; ++i) {
      uint32_t q = next();
      p.s[i].left = (q & 3) == 0 ? 1 : (q & 3) == 1 ? (uint16_t)((q >> 8) & 3) : pick16();
      p.s[i].inc = (q & 4) ? (int32_t)next() : (int32_t)(int16_t)pick16();
    }
    p.next_from_c = pick16();
    a.sp = (r & 0x200) ? next() : (uint32_t)pick16() << 16;
    a.zero = pick16();
    a.p_max = (r & 0x400) ? pick16() : (uint16_t)(a.zero + (pick16() & 0x3FF));
    pick_loop(a.pid);
    uint16_t y = pick16();
    int16_t dy = (int16_t)pick16();
    channel::State b = a;
    slow_calls = 0;
    channel::trajectory_pid_call(&a, y, dy);
    uint8_t slow_a = slow_calls;
    slow_calls = 0;
    channel::trajectory_pid_c(b, y, dy);
    if (slow_a != slow_calls || memcmp(&a, &b, sizeof a) != 0) ++bad;
  }
  return bad;
}

// Random coil timing (as configure() derives it) and shared phase.
static void pick_timing() {
  valve::Timing& t = valve::detail::t;
  uint32_t r = next();
  t.period = (uint16_t)(2 + (r % 1000));
  t.min_pulse = (uint16_t)((next() >> 8) % (t.period / 2 + 1));
  t.hit = (next() & 3) == 0 ? 0 : (uint16_t)((next() >> 8) % 300);
  t.hold_q = (uint16_t)(20 + (next() >> 8) % 260);
  t.scale = (uint16_t)(((uint32_t)t.period * 65536UL + 5000) / 10000);
  valve::derive(t);
  // A quarter of the cases start some channel's period (channel n - 1 - j at j staggers), the rest anywhere.
  valve::detail::phase = (next() & 3) == 0 ? (uint16_t)(t.stagger * ((next() >> 8) & 3))
                                           : (uint16_t)((next() >> 8) % t.period);
}

// A coil in a random state (since 0..127, on a bool).
static void pick_coil(valve::Driver& d) {
  uint8_t raw[5];
  for (uint8_t i = 0; i < 5; ++i) raw[i] = (uint8_t)next();
  raw[3] &= 0x7F;
  raw[4] &= 1;
  memcpy(&d, raw, sizeof d);
}

// Channel coil cases: random timing, phase, modes, outputs and coil states of 1..4 channels, with and without
// exhaust valves; returns the mismatches.
static uint16_t check_drive() {
  uint16_t bad = 0;
  for (uint16_t k = 0; k < 10000; ++k) {
    pick_timing();
    channel::State a[4];
    uint8_t* raw = (uint8_t*)a;
    for (uint16_t i = 0; i < sizeof a; ++i) raw[i] = (uint8_t)next();
    for (uint8_t c = 0; c < 4; ++c) {
      uint32_t r = next();
      a[c].mode = (r & 8) ? (uint8_t)(r >> 24) : (uint8_t)((r >> 4) % 6);
      uint32_t q = next();
      a[c].pid.out = (q & 3) == 0   ? 0
                     : (q & 3) == 1 ? (int16_t)((q & 4) ? 10000 : -10000)
                     : (q & 4)      ? (int16_t)(q >> 16)
                                    : (int16_t)((q >> 8) % 20001) - 10000;
      pick_coil(a[c].supply);
      pick_coil(a[c].exhaust);
    }
    uint32_t r = next();
    bool pairs = r & 1;
    uint8_t n = (uint8_t)(1 + ((r >> 1) & 3));
    channel::State b[4];
    memcpy(b, a, sizeof a);
    uint32_t ra = channel::drive_all_avr(a, n, pairs);
    uint32_t rb = channel::drive_all_c(b, n, pairs);
    if (ra != rb || memcmp(a, b, sizeof a) != 0) ++bad;
  }
  return bad;
}

// Runs every check and reports the mismatches through GPIOR1 / GPIOR2.
int main() {
  uint16_t bad = check_filter();
  bad = (uint16_t)(bad + check_ramp());
  bad = (uint16_t)(bad + check_trajectory());
  bad = (uint16_t)(bad + check_drive());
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
