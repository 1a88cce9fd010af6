// Pressure sensors: per-tick integer filtering of the ADC reading, the transfer + calibration to pascals,
// rail (open/short) detection, the optional supply sensor and the manual-duty potentiometers.
// Fixed point: filtered readings are ADC counts in Q8 (1 count = 256; shifts by 8 are byte moves on AVR),
// so the tick stays float-free and cheap.
#pragma once
#include <stdint.h>

#include "config.h"

namespace sensors {

constexpr uint8_t SUPPLY = cfg::CHANNELS;  // index of the supply sensor in the per-sensor arrays

// Recomputes the filter coefficient, rail thresholds and transfer constants from the settings.
void configure();
// Forgets the filter state (the next tick re-primes from the raw reading).
void reset();
// Samples and filters every sensor (once per tick).
void tick();
// Filtered reading of channel ch (or SUPPLY) in Q8 ADC counts.
int32_t filtered_q8(uint8_t s);
// Channel (or SUPPLY) pressure in Pa from the filtered reading.
float pressure(uint8_t s);
// Filtered Q8 reading that corresponds to pressure pa on sensor s (inverse transfer).
int32_t q8_for_pressure(uint8_t s, float pa);
// ChannelFault bits of a sensor's current reading: SENSOR_LOW / SENSOR_HIGH after SENSOR_PERSIST ticks at a rail.
uint8_t rail_faults(uint8_t s);
// True when a supply sensor is configured and its input (A4) is free (at most 4 channels).
bool supply_fitted();
// Potentiometer of channel ch as a duty 0..10000.
uint16_t pot_duty(uint8_t ch);

}  // namespace sensors
