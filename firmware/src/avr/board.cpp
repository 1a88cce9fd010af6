// Board bring-up order: safe outputs first, then the peripherals; interrupts and the watchdog last.
#include <avr/interrupt.h>
#include <avr/wdt.h>

#include "avr/board.h"

namespace board {

// Outputs safe, then tick timer, ADC and UART (interrupts still off).
void init() {
  cli();
  board_detail::outputs_init();
  board_detail::tick_timer_init();
  board_detail::adc_init();
  board_detail::uart_init();
}

// Interrupts on, watchdog on in reset mode (250 ms).
void start() {
  wdt_enable(WDTO_250MS);
  sei();
}

}  // namespace board
