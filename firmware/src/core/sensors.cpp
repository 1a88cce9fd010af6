#include "sensors.h"

#include "generated/protocol.h"
#include "sensor_filter.h"
#include "mul16.h"
#include "platform.h"
#include "settings.h"

#ifndef __AVR__
namespace platform {
// Portable block read for the host platforms (emulator, tests): n single reads.
void adc_raw_block(uint16_t* dst, uint8_t n) {
  for (uint8_t i = 0; i < n; ++i) dst[i] = adc_raw(i);
}
}  // namespace platform
#endif

namespace sensors {

using namespace proto;

constexpr uint8_t N = cfg::CHANNELS + 1;
constexpr uint8_t N_INPUTS = cfg::CHANNELS <= 4 ? 5 : cfg::CHANNELS;  // inputs 0..N_INPUTS-1 hold every sensor
static_assert(N_INPUTS > 4 && N_INPUTS >= cfg::CHANNELS, "the supply input (A4) and every channel are read");

// Affine transfer of one sensor: count c (Q6) <-> pressure p, p = (c - c0) * g.
struct Transfer {
  int32_t c0;     // Q6 count of 0 Pa (may lie outside the ADC range with a calibration offset)
  uint16_t gm;    // Pa Q8 per Q6 count = gm * 2^-gs, gm in [2^15, 2^16)
  int8_t gs;
};

namespace detail {
Hot hot[N];
}  // namespace detail
using detail::hot;
static Transfer tf[N];
static uint32_t k32[cfg::CHANNELS];  // Q6 counts per 32 Pa, Q16 (channels: trajectory points -> counts)
static bool primed;
static uint8_t alpha_q8;        // filter coefficient 1..255 (256 = no filtering: stored as 0)
static uint16_t raw_low, raw_high;
static bool fitted;

// ADC input of sensor s.
static uint8_t adc_input(uint8_t s) { return s == SUPPLY ? 4 : s; }

// Counts per pascal (Q6) and the count of 0 Pa of sensor s, from the settings:
// c = 65536 * (zero + slope * (p - offset) / gain).
static void transfer(uint8_t s, float& counts_per_pa, float& c0) {
  float zero, slope, gain = 1.0f, offset = 0.0f;
  if (s == SUPPLY) {
    zero = settings::get(Setting::SUPPLY_ZERO);
    slope = settings::get(Setting::SUPPLY_SLOPE);
  } else {
    zero = settings::get(Setting::SENSOR_ZERO, s);
    slope = settings::get(Setting::SENSOR_SLOPE, s);
    gain = settings::get(Setting::CAL_GAIN, s);
    offset = settings::get(Setting::CAL_OFFSET, s);
  }
  counts_per_pa = 65536.0f * slope / gain;
  c0 = 65536.0f * zero - counts_per_pa * offset;
}

// Float -> int32, rounded and saturated.
static int32_t round32(float v) {
  if (v >= 2.1e9f) return 0x7FFFFFFFL;
  if (v <= -2.1e9f) return -0x7FFFFFFFL;
  return (int32_t)(v >= 0.0f ? v + 0.5f : v - 0.5f);
}

// Clamps a count to 0..COUNT_MAX.
static uint16_t clamp_count(int32_t c) { return c < 0 ? 0 : c > COUNT_MAX ? COUNT_MAX : (uint16_t)c; }

// Recomputes the filter coefficient, rail thresholds and transfer constants from the settings.
void configure() {
  float tau = settings::get(Setting::FILTER_TAU);
  float dt = 1.0f / cfg::TICK_HZ;
  // First-order low-pass: alpha = dt / (tau + dt) (backward Euler; exact enough, no exp() needed).
  // Q8 resolution: alpha >= 1/256, so time constants above ~255 ms are limited to ~255 ms.
  int16_t a = (int16_t)(256.0f * dt / (tau + dt) + 0.5f);
  if (a < 1) a = 1;
  alpha_q8 = (uint8_t)(a >= 256 ? 0 : a);
  raw_low = (uint16_t)(settings::get(Setting::SENSOR_LOW) * 1024.0f + 0.5f);
  raw_high = (uint16_t)(settings::get(Setting::SENSOR_HIGH) * 1024.0f + 0.5f);
  for (uint8_t s = 0; s < N; ++s) {
    float cpp, c0;
    transfer(s, cpp, c0);
    Transfer& t = tf[s];
    t.c0 = round32(c0);
    float m = 256.0f / cpp;  // Pa Q8 per count
    int8_t sh = 0;
    while (m < 32768.0f && sh < 60) m *= 2.0f, ++sh;
    while (m >= 65536.0f && sh > -30) m *= 0.5f, --sh;
    uint32_t mi = (uint32_t)(m + 0.5f);
    t.gm = (uint16_t)(mi > 0xFFFF ? 0xFFFF : mi);
    t.gs = sh;
    if (s < cfg::CHANNELS) {
      float k = cpp * 32.0f * 65536.0f;
      k32[s] = k >= 4.2e9f ? 0xFFFFFFFFUL : (uint32_t)(k + 0.5f);
    }
  }
  fitted = cfg::CHANNELS <= 4 && settings::get(Setting::SUPPLY_FITTED) >= 0.5f;
}

// Forgets the filter state.
void reset() {
  primed = false;
  for (uint8_t s = 0; s < N; ++s) hot[s].rail = 0;
}

// Samples and filters every sensor (sensor_filter.h: y += (x - y) * alpha in Q14, rail counters).
__attribute__((noinline)) void tick() {
  const bool prime = !primed;
  const uint8_t a = prime ? 0 : alpha_q8;  // 0: take the reading as it is (priming, or no filtering)
  static uint16_t raw[N > N_INPUTS ? N : N_INPUTS];  // static: no stack frame in the tick
  platform::adc_raw_block(raw, N_INPUTS);  // one interrupt-disable for every input, not one per sensor
  if (adc_input(SUPPLY) != SUPPLY) raw[SUPPLY] = raw[adc_input(SUPPLY)];  // sensor s reads raw[s]
  filter(hot, raw, N, a, raw_low, raw_high);
  primed = true;
}

// Count of 0 Pa on sensor s.
uint16_t zero_count(uint8_t s) { return clamp_count(tf[s].c0); }

// Count for pressure pa (float, outside the tick).
uint16_t count_for_pa(uint8_t s, float pa) {
  float cpp, c0;
  transfer(s, cpp, c0);
  float c = c0 + cpp * pa;
  return c <= 0.0f ? 0 : c >= (float)COUNT_MAX ? COUNT_MAX : (uint16_t)(c + 0.5f);
}

// Count of a pressure in 32 Pa units on channel ch: c0 + p32 * k (k in Q16: integer and fraction parts).
uint16_t count_for_p32(uint8_t ch, int16_t p32) {
  uint32_t k = k32[ch];
  int32_t whole = (int32_t)p32 * (uint16_t)(k >> 16);        // int16 x uint16: fits 32 bits
  int32_t frac = ((int32_t)p32 * (uint16_t)k) >> 16;
  if (whole > (1L << 30)) return COUNT_MAX;
  if (whole < -(1L << 30)) return 0;
  return clamp_count(tf[ch].c0 + whole + frac);  // |c0| stays far below 2^30 for settings in range
}

// Pressure in Pa Q8 of count c on sensor s: (c - c0) * gm * 2^-gs, saturated.
int32_t pa_q8(uint8_t s, uint16_t c) {
  const Transfer& t = tf[s];
  int32_t d = (int32_t)c - t.c0;
  bool neg = d < 0;
  uint32_t mag = (uint32_t)(neg ? -d : d);
  uint32_t p;
  if (mag > 0xFFFF) {
    p = (uint32_t)PA_Q8_MAX;  // beyond any sensor's range: saturate (only with extreme calibration)
  } else {
    p = mul16::uu((uint16_t)mag, t.gm);
    int8_t sh = t.gs;
    for (; sh >= 8; sh = (int8_t)(sh - 8)) p >>= 8;  // whole bytes first: the AVR shifts 32 bits a bit at a time
    for (; sh > 0; --sh) p >>= 1;
    for (; sh < 0 && p <= (uint32_t)PA_Q8_MAX; ++sh) p <<= 1;
    if (p > (uint32_t)PA_Q8_MAX) p = (uint32_t)PA_Q8_MAX;
  }
  return neg ? -(int32_t)p : (int32_t)p;
}

// Sensor s pressure in Pa Q8.
int32_t pressure_q8(uint8_t s) { return pa_q8(s, count(s)); }

// Pascals per Q6 count of sensor s.
float pa_per_count(uint8_t s) {
  float cpp, c0;
  transfer(s, cpp, c0);
  return 1.0f / cpp;
}

// True when a supply sensor is configured and A4 is not a channel input.
bool supply_fitted() { return fitted; }

// Potentiometer of channel ch as a duty 0..10000 (a few counts of dead band at each end).
uint16_t pot_duty(uint8_t ch) {
  uint16_t raw = platform::adc_raw((uint8_t)(8 + ch));
  if (raw <= 8) return 0;
  if (raw >= 1015) return 10000;
  // (raw - 8) * 10000 / 1007 as a multiply and a shift: 10000 * 4096 / 1007 = 40675.
  return (uint16_t)(((uint32_t)(raw - 8) * 40675u + 2048u) >> 12);
}

}  // namespace sensors
