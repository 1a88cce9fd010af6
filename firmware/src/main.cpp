// softgrip firmware for the Arduino Mega 2560: wires the AVR board layer to the portable core.
#include <avr/interrupt.h>
#include <avr/sleep.h>

#include "avr/board.h"
#include "core/app.h"
#include "core/platform.h"

// Sleeps in idle mode (timers, ADC and UART keep running) until the next interrupt, unless a tick is due. The
// check and the sleep are one critical section: `sei` takes effect after the following `sleep`, so an interrupt
// that makes a tick due between the check and the sleep wakes the CPU instead of being slept through.
static void idle_until_interrupt() {
  cli();
  if (!platform::tick_due()) {
    set_sleep_mode(SLEEP_MODE_IDLE);
    sleep_enable();
    sei();
    sleep_cpu();
    sleep_disable();
  }
  sei();
}

// Boot, then the main loop: every pending tick, then the main-loop work.
int main() {
  board::init();
  app::init(board::reset_cause());
  board::start();
  for (;;) {
    while (board::take_tick()) app::tick();  // late ticks (after a slow poll) run back to back
    app::poll();
    idle_until_interrupt();  // every source of work (tick, UART, ADC) is an interrupt
  }
}
