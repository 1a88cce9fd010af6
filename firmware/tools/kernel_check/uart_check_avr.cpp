// AVR side of the UART check: the hand-written RX and UDRE handlers (src/avr/uart.cpp, linked in unchanged) with
// the rings they fill and drain. The runner (kernel_check_run.c --uart) sends ECHO + BURST bytes of a xorshift sequence at
// the line rate. Phase 1: every received byte is compared with the sequence and echoed (the runner compares the
// echo). Phase 2: the program stops reading while BURST more bytes arrive, then reads the ring: its first
// RX_SIZE - 1 bytes must be the sequence's next ones and the rest counted lost. Result: GPIOR1 = mismatches
// (saturated at 255), GPIOR0 = 0xA5 when done.
#include <avr/interrupt.h>
#include <avr/io.h>

#include "avr/board.h"
#include "core/config.h"
#include "core/platform.h"

constexpr uint16_t ECHO = 4000, BURST = 100;
static uint32_t rng = 0x2545F491UL;

// The next byte of the xorshift32 sequence the runner sends.
static uint8_t next_byte() {
  rng ^= rng << 13;
  rng ^= rng >> 17;
  rng ^= rng << 5;
  return (uint8_t)rng;
}

// Busy-waits n iterations (4 cycles each) without reading the UART.
static void wait_loops(uint32_t n) {
  for (volatile uint32_t i = 0; i < n; ++i) {
  }
}

// Runs both phases and reports the mismatches through GPIOR1 / GPIOR0.
int main() {
  board_detail::uart_init();
  sei();
  uint16_t bad = 0;
  for (uint16_t n = 0; n < ECHO;) {
    uint8_t b;
    if (!platform::uart_read(b)) continue;
    if (b != next_byte()) ++bad;
    while (!platform::uart_write(&b, 1)) {
    }
    ++n;
  }
  wait_loops(BURST * 2000UL);  // ~BURST byte times and more: the burst arrives while nothing reads
  uint16_t kept = 0;
  uint8_t b;
  while (platform::uart_read(b)) {
    if (b != next_byte()) ++bad;
    ++kept;
  }
  if (kept != SG_UART_RX_SIZE - 1) ++bad;
  if (platform::uart_rx_overflows() != BURST - (SG_UART_RX_SIZE - 1)) ++bad;
  while (platform::uart_tx_free() != SG_UART_TX_SIZE - 1) {  // the echo has left
  }
  GPIOR1 = bad > 255 ? 255 : (uint8_t)bad;
  GPIOR0 = 0xA5;
  for (;;) {
  }
}
