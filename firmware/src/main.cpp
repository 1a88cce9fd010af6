// softgrip firmware for the Arduino Mega 2560: wires the AVR board layer to the portable core.
#include <avr/interrupt.h>
#include <avr/sleep.h>

#include "avr/board.h"
#include "core/app.h"
#include "core/platform.h"

// Sleeps in idle mode (timers, ADC and UART keep running) until the main loop has work (app::has_work): a wake-up
// that brings none, such as the transmitter's interrupt for the next byte, sleeps again at once. Each check and the
// sleep after it are one critical section: `sei` takes effect after the following `sleep`, so an interrupt that
// brings work between the check and the sleep wakes the CPU instead of being slept through. The sleep mode and SE
// are set once at boot (this is the only `sleep`), so a wake-up without work costs the check, `sei` and `sleep`.
static void idle_until_work() {
  cli();
  while (!app::has_work()) {
    sei();
    sleep_cpu();
    cli();
  }
  sei();
}

// Boot, then the main loop: every pending tick, then the main-loop work.
int main() {
  board::init();
  app::init(board::reset_cause());
  board::start();
  set_sleep_mode(SLEEP_MODE_IDLE);
  sleep_enable();
  for (;;) {
    while (board::take_tick()) app::tick();  // late ticks (after a slow poll) run back to back
    app::poll();
    idle_until_work();  // every source of work (tick, UART) is an interrupt
  }
}
