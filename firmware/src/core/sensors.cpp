#include "sensors.h"

#include "generated/protocol.h"
#include "platform.h"
#include "settings.h"

namespace sensors {

using namespace proto;

constexpr uint8_t N = cfg::CHANNELS + 1;
constexpr int32_t FULL_SCALE_Q8 = 1024L * 256L;  // ratiometric full scale (ADC = Vin * 1024 / Vref) in Q8

static int32_t y[N];           // filtered readings, Q8
static bool primed;
static int16_t alpha_q8;       // filter coefficient 1..256
static uint16_t raw_low, raw_high;
static uint8_t low_count[N], high_count[N];
static float gain_pa[N];       // Pa per Q8 count
static float offset_pa[N];

// ADC input of sensor s.
static uint8_t adc_input(uint8_t s) { return s == SUPPLY ? 4 : s; }

// Recomputes the filter coefficient, rail thresholds and transfer constants from the settings.
void configure() {
  float tau = settings::get(Setting::FILTER_TAU);
  float dt = 1.0f / cfg::TICK_HZ;
  // First-order low-pass: alpha = dt / (tau + dt) (backward Euler; exact enough, no exp() needed).
  // Q8 resolution: alpha >= 1/256, so time constants above ~255 ms are limited to ~255 ms.
  alpha_q8 = (int16_t)(256.0f * dt / (tau + dt) + 0.5f);
  if (alpha_q8 < 1) alpha_q8 = 1;
  raw_low = (uint16_t)(settings::get(Setting::SENSOR_LOW) * 1024.0f + 0.5f);
  raw_high = (uint16_t)(settings::get(Setting::SENSOR_HIGH) * 1024.0f + 0.5f);
  for (uint8_t s = 0; s < N; ++s) {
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
    // p = ((q / FULL_SCALE) - zero) / slope * gain + offset  =  q * gain_pa + offset_pa
    gain_pa[s] = gain / (slope * (float)FULL_SCALE_Q8);
    offset_pa[s] = offset - zero * gain / slope;
  }
}

// Forgets the filter state.
void reset() {
  primed = false;
  for (uint8_t s = 0; s < N; ++s) low_count[s] = high_count[s] = 0;
}

// Samples and filters every sensor.
void tick() {
  for (uint8_t s = 0; s < N; ++s) {
    uint16_t raw = platform::adc_raw(adc_input(s));
    if (raw > 1023) raw = 1023;
    int32_t x = (int32_t)raw << 8;
    y[s] = primed ? y[s] + (((x - y[s]) * alpha_q8) >> 8) : x;
    if (raw < raw_low) {
      if (low_count[s] < 255) ++low_count[s];
    } else {
      low_count[s] = 0;
    }
    if (raw > raw_high) {
      if (high_count[s] < 255) ++high_count[s];
    } else {
      high_count[s] = 0;
    }
  }
  primed = true;
}

// Filtered reading of sensor s in Q8 ADC counts.
int32_t filtered_q8(uint8_t s) { return y[s]; }

// Sensor s pressure in Pa.
float pressure(uint8_t s) { return (float)y[s] * gain_pa[s] + offset_pa[s]; }

// Filtered Q8 reading for pressure pa (clamped to the ADC range).
int32_t q8_for_pressure(uint8_t s, float pa) {
  float q = (pa - offset_pa[s]) / gain_pa[s];
  if (q < 0.0f) return 0;
  if (q > (float)FULL_SCALE_Q8) return FULL_SCALE_Q8;
  return (int32_t)q;
}

// ChannelFault bits of a sensor's reading.
uint8_t rail_faults(uint8_t s) {
  uint8_t f = 0;
  if (low_count[s] >= cfg::SENSOR_PERSIST) f |= 1 << ChannelFault::SENSOR_LOW;
  if (high_count[s] >= cfg::SENSOR_PERSIST) f |= 1 << ChannelFault::SENSOR_HIGH;
  return f;
}

// True when a supply sensor is configured and A4 is not a channel input.
bool supply_fitted() { return cfg::CHANNELS <= 4 && settings::get(Setting::SUPPLY_FITTED) >= 0.5f; }

// Potentiometer of channel ch as a duty 0..10000 (a few counts of dead band at each end).
uint16_t pot_duty(uint8_t ch) {
  uint16_t raw = platform::adc_raw((uint8_t)(8 + ch));
  if (raw <= 8) return 0;
  if (raw >= 1015) return 10000;
  return (uint16_t)(((uint32_t)(raw - 8) * 10000u) / (1015u - 8u));
}

}  // namespace sensors
