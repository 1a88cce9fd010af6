// softgrip firmware for the Arduino Mega 2560: wires the AVR board layer to the portable core.
#include "avr/board.h"
#include "core/app.h"

int main() {
  board::init();
  app::init(board::reset_cause());
  board::start();
  for (;;) {
    if (board::take_tick()) app::tick();
    app::poll();
  }
}
