// The platform interface: what the portable core needs from a board.
// Implemented by src/avr/ on the ATmega2560 and by the native shim on the host (emulator, tests).
// Nothing in src/core/ may include <avr/...>; registers live only behind these functions.
#pragma once
#include <stdint.h>

namespace platform {

// Microseconds since boot (wraps after ~71 min).
uint32_t micros();
// Latest 10-bit conversion of analog input `index` (0..15 = A0..A15), filled by the ADC interrupt.
uint16_t adc_raw(uint8_t index);
// Latest conversions of inputs 0..n-1 into dst, read together (on the AVR under one interrupt-disable; the host
// platforms get the portable fallback in sensors.cpp: n calls of adc_raw).
void adc_raw_block(uint16_t* dst, uint8_t n);
// Drives channel `ch`'s 3/2 supply valve (true = energised: supply -> finger).
void set_valve(uint8_t ch, bool on);
// Drives channel `ch`'s optional 2/2 exhaust valve (true = energised: finger sealed from exhaust).
void set_exhaust(uint8_t ch, bool on);
// Drives every channel's supply and exhaust coils at once (bit c = channel c): set_valve and set_exhaust for all
// channels, one write per port (the tick calls it once, when a coil changed).
void set_coils(uint8_t supply, uint8_t exhaust);
// Pump MOSFET duty, 0..255.
void set_pump(uint8_t duty);
// Status LED.
void set_led(bool on);
// Raw e-stop input: true while the active-low input is pulled low.
bool estop_input();
// Queues n bytes for the UART; returns false and queues nothing when there is not room for all n.
bool uart_write(const uint8_t* data, uint8_t n);
// Free bytes in the UART transmit queue.
uint16_t uart_tx_free();
// Takes one received byte if there is one.
bool uart_read(uint8_t& byte);
// True while a received byte waits to be taken (callable with interrupts disabled).
bool uart_rx_pending();
// Number of bytes lost because the receive queue was full.
uint16_t uart_rx_overflows();
// Feeds the hardware watchdog.
void watchdog_kick();
// Reads n bytes of persistent settings storage at addr.
void storage_read(uint16_t addr, uint8_t* dst, uint16_t n);
// Writes n bytes of persistent settings storage at addr (only changed bytes need be written).
void storage_write(uint16_t addr, const uint8_t* src, uint16_t n);
// Marks the start (true) and end (false) of the control tick, for cycle measurement.
void tick_marker(bool in_tick);
// CPU cycles spent in the last control tick (0 when the platform cannot measure it).
uint16_t tick_cycles();
// True while a control tick is due and has not run yet (main-loop work yields to it between frames).
bool tick_due();

}  // namespace platform
