#include "pid.h"

namespace pid {

// Float gain (duty Q14 per unit) as mantissa and scale code: the smallest scale whose mantissa fits 16 bits.
static void encode(float v, uint16_t& m, uint8_t& s) {
  m = 0;
  s = 1;
  if (!(v > 0.0f)) return;
  float q = v * 256.0f;
  for (s = 0; s < 3 && q >= 65535.5f; ++s) q *= (1.0f / 256.0f);
  m = q >= 65535.5f ? 65535 : (uint16_t)(q + 0.5f);
}

// Gains from the SI settings.
Gains make(float kp, float ki, float kd, float kff, float pa_per_count, float dt) {
  const float unit = pa_per_count * (float)FULL * 16384.0f;  // duty Q14 per (1/Pa) per count
  const float v[4] = {kp * unit, ki * dt * unit, kd / dt * unit, kff * unit};
  Gains g;
  for (uint8_t i = 0; i < 4; ++i) {
    encode(v[i], g.m[i], g.s[i]);
  }
  return g;
}

// Value of one gain.
float value(const Gains& g, uint8_t i) {
  uint8_t s = g.s[i];
  float v = (float)g.m[i] * (1.0f / 256.0f);
  for (uint8_t k = 0; k < s; ++k) v *= 256.0f;
  return v;
}

}  // namespace pid
