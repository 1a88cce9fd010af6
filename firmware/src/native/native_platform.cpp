// platform.h on the host: simulated time and pins for the native emulator backend.
#include "platform.h"

#include "config.h"
#include "native_board.h"

namespace platform {

uint32_t micros() { return (uint32_t)((board::s.cycle - board::s.boot_cycle) / 16u); }

uint16_t adc_raw(uint8_t index) { return index < 16 ? board::s.adc[index] : 0; }

void set_valve(uint8_t ch, bool on) {
  uint8_t v = on ? (uint8_t)(board::s.valves | (1u << ch)) : (uint8_t)(board::s.valves & ~(1u << ch));
  if (v != board::s.valves) board::emit_port('A', board::s.valves = v);
}

void set_exhaust(uint8_t ch, bool on) {
  uint8_t v = on ? (uint8_t)(board::s.exhaust | (1u << ch)) : (uint8_t)(board::s.exhaust & ~(1u << ch));
  if (v != board::s.exhaust) board::emit_port('C', board::s.exhaust = v);
}

void set_coils(uint8_t supply, uint8_t exhaust) {
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) set_valve(c, (supply >> c) & 1);
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) set_exhaust(c, (exhaust >> c) & 1);
}

void set_pump(uint8_t duty) {
  if (duty != board::s.pump) board::emit_pump(board::s.pump = duty);
}

void set_led(bool on) {
  uint8_t v = on ? 0x80 : 0;
  if (v != board::s.led) board::emit_port('B', board::s.led = v);
}

bool estop_input() { return board::s.estop_pressed; }

bool uart_write(const uint8_t* data, uint8_t n) { return board::tx_push(data, n); }

uint16_t uart_tx_free() { return board::tx_free(); }

bool uart_read(uint8_t& byte) { return board::rx_pop(byte); }

uint16_t uart_rx_overflows() { return board::s.rx_overflows; }

// The native backend has no hardware watchdog to feed.
void watchdog_kick() {}

void storage_read(uint16_t addr, uint8_t* dst, uint16_t n) { board::eeprom_read(addr, dst, n); }

void storage_write(uint16_t addr, const uint8_t* src, uint16_t n) { board::eeprom_write(addr, src, n); }

void tick_marker(bool in_tick) {
  if (!in_tick) board::s.ticks++;
}

// Host instructions are not AVR cycles: the native backend reports 0 (cannot measure).
uint16_t tick_cycles() { return 0; }
// The host runs ticks and main-loop work in turn: a tick is never due during the work.
bool tick_due() { return false; }

}  // namespace platform
