// PID pressure controller in fixed point, run at the control rate (cfg::CONTROL_HZ) in the sensor's count domain:
// P on error, I with clamping anti-windup, D on measurement, setpoint feed-forward. Inputs are Q6 ADC counts (int16), the output
// sum is duty units in Q14. Every product is one 16x16->32-bit multiply; gains are a 16-bit mantissa with a
// byte-aligned scale (a shift by a multiple of 8: byte moves, no shift loops), converted once by make().
#pragma once
#include <stdint.h>

#include "mul16.h"

namespace pid {

constexpr int32_t FULL = 10000;              // output: duty units, 10000 = 100 %
constexpr int32_t FULL_Q = FULL << 14;       // the output sum and the integrator are duty units in Q14
constexpr int32_t TERM_MAX = 1L << 28;       // each term saturates at ~1.6 x full scale (sums stay in 31 bits)
constexpr uint8_t KP = 0, KI = 1, KD = 2, KFF = 3;

// Gains in duty Q14 per Q6 count: value of gain i = m[i] * 2^(8 * s[i] - 8).
struct Gains {
  uint16_t m[4];  // kp (per count of error), ki (per count per update), kd (per count of change per update), kff
  uint8_t s[4];   // scale code 0..3 of each (a byte each: no unpacking in the tick)
};

// Gains from the SI settings: kp [1/Pa], ki [1/(Pa s)], kd [s/Pa], kff [1/Pa]; pa_per_count = pascals per Q6
// count of the channel's sensor; dt = control period [s].
Gains make(float kp, float ki, float kd, float kff, float pa_per_count, float dt);
// Value of one gain (duty Q14 per unit), for tests and documentation.
float value(const Gains& g, uint8_t i);
// Inline below (the control update of one channel runs them):
// e * gain with e's sign, saturated at +-TERM_MAX (scale s = 0..3) -- mul_sat(e, m, s);
// a * gain for a non-negative input, saturated at TERM_MAX -- mul_sat_u(a, m, s);
// One update. e = setpoint - measurement (Q6 counts, saturated), dy = change of the filtered reading since the last
// update (Q6 counts; used when derivative is true, i.e. not on the first step), ff = setpoint above 0 Pa (Q6 counts).
// integral: duty Q14, kept inside the output range. Output 0..FULL, or -FULL..FULL with bidirectional.

// Saturates p at +-TERM_MAX (2^28): |p| < 2^28 exactly when the top byte is -16..15, one 8-bit compare each way.
inline int32_t sat(int32_t p) {
  int8_t top = (int8_t)((uint32_t)p >> 24);
  return top >= 16 ? TERM_MAX : top < -16 ? -TERM_MAX : p;
}

// e * m * 2^(8s - 8), saturated: one 16x16 multiply, then a byte shift.
__attribute__((always_inline)) inline int32_t mul_sat(int16_t e, uint16_t m, uint8_t s) {
  int32_t p = mul16::su(e, m);  // |p| < 2^31
  if (s == 0) return p >> 8;   // |p| / 256 < 2^23
  if (s == 1) return sat(p);
  if (s == 2) return p >= (TERM_MAX >> 8) ? TERM_MAX : p <= -(TERM_MAX >> 8) ? -TERM_MAX : p * 256;
  return p >= (TERM_MAX >> 16) ? TERM_MAX : p <= -(TERM_MAX >> 16) ? -TERM_MAX : p * 65536;
}

// a * m * 2^(8s - 8) for a >= 0, saturated.
__attribute__((always_inline)) inline int32_t mul_sat_u(uint16_t a, uint16_t m, uint8_t s) {
  uint32_t p = mul16::uu(a, m);
  if (s == 0) return (int32_t)(p >> 8);
  if (s == 1) return p > (uint32_t)TERM_MAX ? TERM_MAX : (int32_t)p;
  if (s == 2) return p >= (uint32_t)(TERM_MAX >> 8) ? TERM_MAX : (int32_t)(p << 8);
  return p >= (uint32_t)(TERM_MAX >> 16) ? TERM_MAX : (int32_t)(p << 16);
}

// One PID update; the integrator only moves when that does not push a saturated output further.
__attribute__((always_inline)) inline int16_t step(int32_t& integral, const Gains& g, int16_t e, int16_t dy,
                                                     uint16_t ff, bool derivative, bool bidirectional) {
  int32_t base = mul_sat(e, g.m[KP], g.s[KP]);  // |base| <= 3 TERM_MAX
  if (derivative && g.m[KD]) base -= mul_sat(dy, g.m[KD], g.s[KD]);
  if (g.m[KFF]) base += mul_sat_u(ff, g.m[KFF], g.s[KFF]);
  int32_t i = integral;
  const int32_t hi = FULL_Q, lo = bidirectional ? -FULL_Q : 0;
  if (g.m[KI] && e != 0) {  // e = 0 adds nothing
    int32_t trial = i + mul_sat(e, g.m[KI], g.s[KI]);  // |trial| <= FULL_Q + TERM_MAX
    int32_t sum = base + trial;
    if (e > 0 ? sum <= hi : sum >= lo) i = trial;  // not while that pushes a saturated output further
  }
  // Keep the integrator itself inside the output range so it recovers at once when the error changes sign.
  if (i > hi) i = hi;
  else if (i < lo) i = lo;
  integral = i;
  int32_t out = base + i;
  if (out > hi) out = hi;
  if (out < lo) out = lo;
  // Q14 -> units, rounded: (out + 2^13) >> 14 from the top 16 bits and 2 bits of the byte below (no shift loop).
  uint32_t r = (uint32_t)(out + 0x2000L);
  return (int16_t)(((uint16_t)(r >> 16) << 2) | ((uint8_t)(r >> 8) >> 6));
}

// One controller: its state and its constants.
struct Loop {
  int32_t integral;  // duty Q14, kept inside the output range
  int16_t out;       // last output, duty units (-FULL..FULL)
  Gains gains;
  uint16_t zero;     // count of 0 Pa: feed-forward acts on the setpoint above it
  uint16_t y_last;   // filtered reading at the last update (derivative on measurement)
  uint8_t flags;     // DERIVATIVE (set by every update: not on the first), BIDIRECTIONAL (output -FULL..FULL)
};

// a - b saturated to int16, in 16-bit arithmetic (no widening to 32 bits).
inline int16_t diff_sat16(uint16_t a, uint16_t b) {
  if (a >= b) {
    uint16_t d = (uint16_t)(a - b);
    return d > 32767u ? (int16_t)32767 : (int16_t)d;
  }
  uint16_t d = (uint16_t)(b - a);
  return d >= 32768u ? (int16_t)-32768 : (int16_t)-(int16_t)d;
}

constexpr uint8_t DERIVATIVE = 1, BIDIRECTIONAL = 2;  // update() flags

// One update of loop l towards count sp from the filtered reading y, with the derivative on the change of y since
// the last update (not on the first) and feed-forward on the setpoint above l.zero.
inline void update(Loop& l, uint16_t sp, uint16_t y) {
  uint16_t ff = sp > l.zero ? (uint16_t)(sp - l.zero) : 0;
  int16_t dy = diff_sat16(y, l.y_last);
  l.y_last = y;
  l.out = step(l.integral, l.gains, diff_sat16(sp, y), dy, ff, l.flags & DERIVATIVE, l.flags & BIDIRECTIONAL);
  l.flags |= DERIVATIVE;
}

}  // namespace pid
