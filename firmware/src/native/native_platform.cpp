// platform.h on the host: simulated time and pins for the native emulator backend.
#include "platform.h"

#include "config.h"
#include "native_board.h"

namespace platform {

// Microseconds since boot from the emulated cycle count.
uint32_t micros() { return (uint32_t)((board::s.cycle - board::s.boot_cycle) / 16u); }

// The latest 10-bit code of analog input index.
uint16_t adc_raw(uint8_t index) { return index < 16 ? board::s.adc[index] : 0; }

// Channel ch's supply coil (port A), emitted when it changes.
void set_valve(uint8_t ch, bool on) {
  uint8_t v = on ? (uint8_t)(board::s.valves | (1u << ch)) : (uint8_t)(board::s.valves & ~(1u << ch));
  if (v != board::s.valves) board::emit_port('A', board::s.valves = v);
}

// Channel ch's exhaust coil (port C), emitted when it changes.
void set_exhaust(uint8_t ch, bool on) {
  uint8_t v = on ? (uint8_t)(board::s.exhaust | (1u << ch)) : (uint8_t)(board::s.exhaust & ~(1u << ch));
  if (v != board::s.exhaust) board::emit_port('C', board::s.exhaust = v);
}

// Every channel's coils.
void set_coils(uint8_t supply, uint8_t exhaust) {
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) set_valve(c, (supply >> c) & 1);
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) set_exhaust(c, (exhaust >> c) & 1);
}

// Pump duty, emitted when it changes.
void set_pump(uint8_t duty) {
  if (duty != board::s.pump) board::emit_pump(board::s.pump = duty);
}

// Status LED (port B bit 7), emitted when it changes.
void set_led(bool on) {
  uint8_t v = on ? 0x80 : 0;
  if (v != board::s.led) board::emit_port('B', board::s.led = v);
}

// True while the emulated e-stop input is pressed.
bool estop_input() { return board::s.estop_pressed; }

// Queues n bytes for the UART.
bool uart_write(const uint8_t* data, uint8_t n) { return board::tx_push(data, n); }

// Free bytes in the UART transmit queue.
uint16_t uart_tx_free() { return board::tx_free(); }

// Takes one received byte if there is one.
bool uart_read(uint8_t& byte) { return board::rx_pop(byte); }

// True while the receive queue holds a byte.
bool uart_rx_pending() { return board::rx_waiting(); }

// Bytes lost to a full receive queue.
uint16_t uart_rx_overflows() { return board::s.rx_overflows; }

// The native backend has no hardware watchdog to feed.
void watchdog_kick() {}

// Reads the emulated EEPROM.
void storage_read(uint16_t addr, uint8_t* dst, uint16_t n) { board::eeprom_read(addr, dst, n); }

// Writes the emulated EEPROM.
void storage_write(uint16_t addr, const uint8_t* src, uint16_t n) { board::eeprom_write(addr, src, n); }

// Counts the ticks (end of each).
void tick_marker(bool in_tick) {
  if (!in_tick) board::s.ticks++;
}

// Host instructions are not AVR cycles: the native backend reports 0 (cannot measure).
uint16_t tick_cycles() { return 0; }
// The host runs ticks and main-loop work in turn: a tick is never due during the work.
bool tick_due() { return false; }

}  // namespace platform
