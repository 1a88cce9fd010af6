// Pressure sensors: per-tick integer filtering of the ADC reading, rail (open/short) detection, the transfer and
// per-channel calibration, the optional supply sensor and the manual-duty potentiometers.
// The control tick works in the sensor's own count domain: filtered readings are Q6 ADC counts in 16 bits
// (10-bit reading << 6). Pascals appear only at the edges: setpoints are converted to counts when commanded
// (count_for_pa, float, outside the tick), trajectory points once per segment (count_for_p32, two 16x16
// multiplies), and readings back to pascals for replies and telemetry (pressure_q8, main loop).
#pragma once
#include <stdint.h>

#include "config.h"
#include "generated/protocol.h"

namespace sensors {

constexpr uint8_t SUPPLY = cfg::CHANNELS;   // index of the supply sensor in the per-sensor arrays
constexpr int32_t PA_Q8_MAX = 0x3FFFFFFFL;  // pressures saturate at +-4.2 MPa in Pa Q8 (far beyond p_trip)
constexpr uint16_t COUNT_MAX = 0xFFFF;      // counts are clamped to 0..COUNT_MAX (the ADC reaches 1023 << 6)

// Recomputes the filter coefficient, rail thresholds and transfer constants from the settings.
void configure();
// Forgets the filter state (the next tick re-primes from the raw reading).
void reset();
// Samples and filters every sensor (once per tick).
void tick();
#ifdef __AVR__
typedef __uint24 Filtered;  // Q6 count << 8 (Q14): 24 bits, the low byte keeps the filter's fraction
#else
typedef uint32_t Filtered;
#endif
namespace detail {
// What the tick reads of one sensor (sensors.cpp owns it; the accessors below are inline for the tick).
struct Hot {
  Filtered y;    // filtered reading, Q14 counts
  uint8_t rail;  // ticks at a rail (saturating, bits 0..6) | bit 7: at the high rail
};
extern Hot hot[cfg::CHANNELS + 1];
}  // namespace detail
// Filtered reading of channel ch (or SUPPLY) in Q6 ADC counts.
inline uint16_t count(uint8_t s) { return (uint16_t)(detail::hot[s].y >> 8); }
// Count (Q6, clamped) of 0 Pa on sensor s: the lowest setpoint.
uint16_t zero_count(uint8_t s);
// Count (Q6, clamped) that corresponds to pressure pa on sensor s (float; outside the tick).
uint16_t count_for_pa(uint8_t s, float pa);
// Count (Q6, clamped) of a pressure in 32 Pa units on channel ch (integer, two 16x16 multiplies; tick-safe).
uint16_t count_for_p32(uint8_t ch, int16_t p32);
// Pressure in Pa Q8 of count c on sensor s (main loop: replies and telemetry).
int32_t pa_q8(uint8_t s, uint16_t c);
// Channel (or SUPPLY) pressure in Pa Q8 from the filtered reading.
int32_t pressure_q8(uint8_t s);
// Pascals per Q6 count of sensor s (the transfer's slope, for gain conversion).
float pa_per_count(uint8_t s);
// ChannelFault bits of a sensor's current reading: SENSOR_LOW / SENSOR_HIGH after SENSOR_PERSIST ticks at a rail.
inline uint8_t rail_faults(uint8_t s) {
  uint8_t r = detail::hot[s].rail;
  if ((r & 0x7F) < cfg::SENSOR_PERSIST) return 0;
  return (uint8_t)(1 << ((r & 0x80) ? proto::ChannelFault::SENSOR_HIGH : proto::ChannelFault::SENSOR_LOW));
}
// True when a supply sensor is configured and its input (A4) is free (at most 4 channels).
bool supply_fitted();
// Potentiometer of channel ch as a duty 0..10000.
uint16_t pot_duty(uint8_t ch);

}  // namespace sensors
