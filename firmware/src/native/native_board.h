// The simulated board behind the native shim: time, pins, analog inputs, UART queues and EEPROM image.
// native_platform.cpp implements platform.h on top of it; native_main.cpp drives it with the lockstep protocol.
#pragma once
#include <stdint.h>

namespace board {

constexpr uint64_t F_CPU_HZ = 16000000ULL;
constexpr uint32_t EEPROM_BYTES = 4096;

struct State {
  uint64_t cycle;            // simulated 16 MHz cycles since the harness started (monotonic across resets)
  uint64_t boot_cycle;       // cycle of the last reset (micros() counts from here, as on the MCU)
  uint16_t adc[16];          // 10-bit codes the "ADC" returns
  uint8_t valves, exhaust, led, pump;
  bool estop_pressed;
  uint16_t rx_overflows;
  uint64_t ticks;
};

extern State s;

// Records an output change as a lockstep event ('P' port/value or 'M' pump duty).
void emit_port(char port, uint8_t value);
void emit_pump(uint8_t duty255);
// UART: the core's side (queue sizes from config.h).
bool tx_push(const uint8_t* data, uint8_t n);
uint16_t tx_free();
bool rx_pop(uint8_t& b);
bool rx_waiting();
// EEPROM image, written through to the backing file.
void eeprom_read(uint16_t addr, uint8_t* dst, uint16_t n);
void eeprom_write(uint16_t addr, const uint8_t* src, uint16_t n);

}  // namespace board
