// The AVR board layer's own entry points, used only by main.cpp (the core sees the board through platform.h).
#pragma once
#include <stdint.h>

namespace board {
// Outputs to their safe state first, then Timer1 tick, ADC, UART0, Timer2 pump PWM, e-stop input (interrupts off).
void init();
// MCUSR as read (and cleared) in .init3 before anything else ran.
uint8_t reset_cause();
// Enables interrupts and the hardware watchdog (reset mode).
void start();
// True once per fired 1 kHz tick (takes one of the ticks the ISR counted as pending).
bool take_tick();
}  // namespace board

// Per-peripheral set-up, called by board::init().
namespace board_detail {
void tick_timer_init();
void adc_init();
void uart_init();
void outputs_init();
}  // namespace board_detail
