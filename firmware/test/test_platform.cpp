#include "test_platform.h"

#include <math.h>
#include <string.h>

#include "app.h"
#include "platform.h"

namespace sim {

Plant plant;
Outputs out;
bool estop_pressed;
uint32_t tx_bytes_per_tick = 25;
std::vector<uint8_t> tx_wire;
std::deque<uint8_t> rx_queue;
static std::deque<uint8_t> tx_queue;
uint8_t eeprom[4096];
uint32_t eeprom_writes;
std::vector<uint32_t> eeprom_write_ticks;
uint32_t now_ticks;
static uint16_t rx_lost;

// Fresh plant, outputs, UART and time.
void reset(bool wipe_eeprom) {
  plant = Plant();
  out = Outputs();
  estop_pressed = false;
  tx_bytes_per_tick = 25;
  tx_wire.clear();
  tx_queue.clear();
  rx_queue.clear();
  now_ticks = 0;
  rx_lost = 0;
  eeprom_writes = 0;
  eeprom_write_ticks.clear();
  if (wipe_eeprom) memset(eeprom, 0xFF, sizeof(eeprom));
}

// Boots the firmware.
void boot(uint8_t reset_cause) { app::init(reset_cause); }

// ADC reading of pressure pa with the default transfer (0.04 + 1.2858e-6 * p) * 1024.
uint16_t adc_for(double pa) {
  double f = 0.04 + 1.2858e-6 * pa;
  double raw = floor(f * 1024.0);
  if (raw < 0) raw = 0;
  if (raw > 1023) raw = 1023;
  return (uint16_t)raw;
}

// Advances the plant by dt with the current coil states.
static void plant_step(double dt) {
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    double& p = plant.p[c];
    bool exhaust_sealed = out.exhaust[c];
    if (out.valve[c]) {
      p += (plant.supply_pa - p) * (1.0 - exp(-dt / plant.tau_fill));
    } else if (!exhaust_sealed) {
      p += (0.0 - p) * (1.0 - exp(-dt / plant.tau_vent));
    } else {
      p += (0.0 - p) * (1.0 - exp(-dt / plant.leak_tau));
    }
  }
}

// One tick.
void step() {
  for (int i = 0; i < 4; ++i) plant_step(0.00025);
  ++now_ticks;
  app::tick();
  app::poll();
  for (uint32_t i = 0; i < tx_bytes_per_tick && !tx_queue.empty(); ++i) {
    tx_wire.push_back(tx_queue.front());
    tx_queue.pop_front();
  }
}

// n ticks.
void run(uint32_t n) {
  for (uint32_t i = 0; i < n; ++i) step();
}

}  // namespace sim

namespace platform {

using namespace sim;

// Microseconds from the simulated tick count.
uint32_t micros() { return now_ticks * 1000u; }

// The ADC code of the test plant's pressure, supply or potentiometer on input index.
uint16_t adc_raw(uint8_t index) {
  if (index < cfg::CHANNELS) {
    if (plant.sensor_override[index] >= 0) return (uint16_t)plant.sensor_override[index];
    return adc_for(plant.p[index]);
  }
  if (index == 4 && cfg::CHANNELS <= 4) return adc_for(plant.supply_sensor_pa);
  if (index >= 8 && index < 8 + cfg::CHANNELS) return plant.pot[index - 8];
  return 0;
}

// Channel ch's supply coil.
void set_valve(uint8_t ch, bool on) { if (ch < cfg::CHANNELS) out.valve[ch] = on; }
// Channel ch's exhaust coil.
void set_exhaust(uint8_t ch, bool on) { if (ch < cfg::CHANNELS) out.exhaust[ch] = on; }
// Every channel's coils.
void set_coils(uint8_t supply, uint8_t exhaust) {
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) set_valve(c, (supply >> c) & 1), set_exhaust(c, (exhaust >> c) & 1);
}
// Pump duty.
void set_pump(uint8_t duty) { out.pump = duty; }
// Status LED.
void set_led(bool on) { out.led = on; }
// True while the test presses the e-stop.
bool estop_input() { return estop_pressed; }

// Free bytes in the transmit queue.
uint16_t uart_tx_free() { return (uint16_t)(cfg::UART_TX_SIZE - 1 - tx_queue.size()); }

// Queues n bytes whole, or nothing.
bool uart_write(const uint8_t* data, uint8_t n) {
  if (uart_tx_free() < n) return false;
  for (uint8_t i = 0; i < n; ++i) tx_queue.push_back(data[i]);
  return true;
}

// True while the test's receive queue holds a byte.
bool uart_rx_pending() { return !rx_queue.empty(); }

// Takes one received byte if there is one.
bool uart_read(uint8_t& byte) {
  if (rx_queue.empty()) return false;
  byte = rx_queue.front();
  rx_queue.pop_front();
  return true;
}

// Bytes lost to a full receive queue.
uint16_t uart_rx_overflows() { return rx_lost; }
// No watchdog in the tests.
void watchdog_kick() {}

// Reads the simulated EEPROM.
void storage_read(uint16_t addr, uint8_t* dst, uint16_t n) {
  for (uint16_t i = 0; i < n; ++i) dst[i] = eeprom[(addr + i) % sizeof(eeprom)];
}

// Writes the simulated EEPROM, counting and stamping every byte.
void storage_write(uint16_t addr, const uint8_t* src, uint16_t n) {
  for (uint16_t i = 0; i < n; ++i) {
    eeprom[(addr + i) % sizeof(eeprom)] = src[i];
    ++eeprom_writes;
    eeprom_write_ticks.push_back(now_ticks);
  }
}

// No cycle instrument in the tests.
void tick_marker(bool) {}
// The tests cannot measure cycles: 0.
uint16_t tick_cycles() { return 0; }
// The host runs ticks and main-loop work in turn: a tick is never due during the work.
bool tick_due() { return false; }

}  // namespace platform
