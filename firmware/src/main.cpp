// softgrip firmware for the Arduino Mega 2560: wires the AVR board layer to the portable core.
#include "avr/board.h"
#include "core/app.h"

// Boot, then the main loop: every pending tick, then the main-loop work.
int main() {
  board::init();
  app::init(board::reset_cause());
  board::start();
  for (;;) {
    while (board::take_tick()) app::tick();  // late ticks (after a slow poll) run back to back
    app::poll();
  }
}
