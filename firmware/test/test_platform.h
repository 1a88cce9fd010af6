// Native test platform: implements platform.h for the unit tests with a small pneumatic test plant, a UART that
// drains at the line rate, an EEPROM array and the e-stop input. One sim::step() = one control tick.
#pragma once
#include <stdint.h>

#include <deque>
#include <vector>

#include "config.h"

namespace sim {

struct Plant {
  double supply_pa = 600000.0;   // source pressure behind the supply valve
  double tau_fill = 0.15;        // s, finger filling time constant through an open supply valve
  double tau_vent = 0.10;        // s, venting time constant to atmosphere
  double leak_tau = 1e9;         // s, leak while sealed
  double p[cfg::CHANNELS] = {};  // Pa gauge
  int sensor_override[cfg::CHANNELS];  // -1 = healthy, else raw ADC value
  double supply_sensor_pa = 500000.0;
  uint16_t pot[cfg::CHANNELS] = {};
  Plant() { for (auto& s : sensor_override) s = -1; }
};

struct Outputs {
  bool valve[cfg::CHANNELS] = {};
  bool exhaust[cfg::CHANNELS] = {};
  uint8_t pump = 0;
  bool led = false;
};

extern Plant plant;
extern Outputs out;
extern bool estop_pressed;
extern uint32_t tx_bytes_per_tick;   // UART drain per tick (250000 Bd = 25 B/ms)
extern std::vector<uint8_t> tx_wire; // bytes the device sent (drained)
extern std::deque<uint8_t> rx_queue; // bytes to the device
extern uint8_t eeprom[4096];
extern uint32_t eeprom_writes;
extern std::vector<uint32_t> eeprom_write_ticks;
extern uint32_t now_ticks;

// Fresh plant, outputs, UART and time (EEPROM kept unless wipe_eeprom).
void reset(bool wipe_eeprom);
// Boots the firmware (app::init) with reset cause bits.
void boot(uint8_t reset_cause = 1);
// One tick: plant over 1 ms with the current outputs, then app::tick() and app::poll(), then the UART drains.
void step();
// n ticks.
void run(uint32_t n);
// ADC reading of pressure pa with the default MPX5700 transfer.
uint16_t adc_for(double pa);

}  // namespace sim
