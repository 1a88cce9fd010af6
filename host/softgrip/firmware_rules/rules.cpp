// The firmware core's own rules as a host library (softgrip.firmware_rules): settings and their defaults, the valve
// soft-PWM driver, and the sensor path (transfer, calibration, filter), for the diagnosis replay and its synthetic
// truth. Every firmware/src/core source is compiled in; this file adds a platform that reads the ADC from a buffer
// and does nothing else, and a C interface. Core symbols used: settings::init/set/get, valve::configure/timing,
// valve::Driver::reset/latch/advance/open, sensors::configure/reset/tick/count/pa_q8, cfg::CHANNELS.
#include <stdint.h>
#include <string.h>

#include <vector>

#include "config.h"
#include "platform.h"
#include "sensors.h"
#include "settings.h"
#include "valve_pwm.h"

namespace {
uint16_t adc[16];  // what adc_raw returns: the replay's readings of the current tick
}

namespace platform {
uint32_t micros() { return 0; }
uint16_t adc_raw(uint8_t index) { return index < 16 ? adc[index] : 0; }
void set_valve(uint8_t, bool) {}
void set_exhaust(uint8_t, bool) {}
void set_coils(uint8_t, uint8_t) {}
void set_pump(uint8_t) {}
void set_led(bool) {}
bool estop_input() { return false; }
bool uart_write(const uint8_t*, uint8_t) { return true; }
uint16_t uart_tx_free() { return 0; }
bool uart_read(uint8_t&) { return false; }
bool uart_rx_pending() { return false; }
uint16_t uart_rx_overflows() { return 0; }
void watchdog_kick() {}
void storage_read(uint16_t, uint8_t* dst, uint16_t n) { memset(dst, 0xFF, n); }
void storage_write(uint16_t, const uint8_t*, uint16_t) {}
void tick_marker(bool) {}
uint16_t tick_cycles() { return 0; }
bool tick_due() { return false; }
}  // namespace platform

extern "C" {

// Channels the core is built for (per-channel settings and sensors).
int fr_channels() { return cfg::CHANNELS; }

// Loads every setting's default (the generated table).
void fr_defaults() { settings::init(); }

// Stores setting id for channel ch (0-based; ignored for global settings); returns the core's status (0 = OK).
int fr_set(int id, int ch, float value) { return settings::set((uint8_t)id, (uint8_t)ch, value); }

// Value of setting id for channel ch.
float fr_get(int id, int ch) { return settings::get((uint8_t)id, (uint8_t)ch); }

// Derives the valve timing and the sensor constants from the settings and forgets the filter state.
void fr_configure() {
  valve::configure();
  sensors::configure();
  sensors::reset();
}

// Valve timing in ticks: period, min_pulse, hit, hold_q (0..256).
void fr_timing(int* out) {
  const valve::Timing& t = valve::timing();
  out[0] = t.period;
  out[1] = t.min_pulse;
  out[2] = t.hit;
  out[3] = t.hold_q;
}

// Valve state (1 = open) of n coils over n_ticks ticks from duty[tick * n + c] (0..10000); coil c's period
// starts where (tick + phase[c]) % period == 0, and the period running at tick 0 is latched at tick 0.
void fr_coils(int n_ticks, int n, const uint16_t* duty, const int* phase, uint8_t* open) {
  const uint16_t period = valve::timing().period;
  std::vector<valve::Driver> drv((size_t)n);
  std::vector<uint16_t> ph((size_t)n);
  for (int c = 0; c < n; ++c) {
    drv[c].reset();
    int p = phase[c] % period;
    ph[c] = (uint16_t)(p < 0 ? p + period : p);
  }
  for (int k = 0; k < n_ticks; ++k) {
    for (int c = 0; c < n; ++c) {
      uint16_t d = duty[(size_t)k * n + c];
      if (ph[c] == 0 || k == 0) drv[c].latch(d);
      drv[c].advance(d, ph[c]);
      open[(size_t)k * n + c] = drv[c].open() ? 1 : 0;
      if (++ph[c] >= period) ph[c] = 0;
    }
  }
}

// The sensor path over n_ticks ticks: raw[tick * 5 + s] are the 10-bit readings of channels 0..3 and the supply
// input (A4); out_q8[tick * 5 + s] the filtered, calibrated pressures (Pa Q8) the core reports after that tick.
void fr_sensors(int n_ticks, const uint16_t* raw, int32_t* out_q8) {
  const int n_ch = cfg::CHANNELS < 4 ? cfg::CHANNELS : 4;
  sensors::reset();
  for (int k = 0; k < n_ticks; ++k) {
    for (int s = 0; s < 5; ++s) adc[s] = raw[(size_t)k * 5 + s];
    sensors::tick();
    for (int s = 0; s < n_ch; ++s) out_q8[(size_t)k * 5 + s] = sensors::pressure_q8((uint8_t)s);
    out_q8[(size_t)k * 5 + 4] = sensors::pressure_q8(sensors::SUPPLY);
  }
  sensors::reset();
}

// The filter coefficient the core configured, in 1/256 (256 = no filtering), read from its step response.
int fr_filter_alpha_q8() {
  sensors::reset();
  memset(adc, 0, sizeof adc);
  sensors::tick();
  adc[0] = 1023;
  sensors::tick();
  uint16_t c = sensors::count(0);
  sensors::reset();
  return (int)((float)c / 255.75f + 0.5f);
}

// Pressure (Pa Q8) of every Q6 count 0..65535 on sensor s (0..CHANNELS-1, or CHANNELS for the supply).
void fr_pa_table(int s, int32_t* out) {
  for (uint32_t c = 0; c <= 0xFFFF; ++c) out[c] = sensors::pa_q8((uint8_t)s, (uint16_t)c);
}

}  // extern "C"
