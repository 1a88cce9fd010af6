// UART0 at SG_BAUD (U2X: UBRR = F_CPU / (8 * baud) - 1; 250000 Bd -> UBRR 7, exact at 16 MHz).
// RX and UDRE ISRs move one byte to/from ring buffers; the main loop never waits on the UART.
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "avr/board.h"
#include "avr/board_mega2560.h"
#include "core/config.h"
#include "core/platform.h"

static_assert(SG_UART_RX_SIZE >= 2 && SG_UART_RX_SIZE <= 256, "rx ring: 2..256 bytes");
static_assert(SG_UART_TX_SIZE >= 2 && SG_UART_TX_SIZE <= 256, "tx ring: 2..256 bytes");
// Ring index after i (any ring size: a compare instead of a mask).
static inline uint8_t next_rx(uint8_t i) { return (uint8_t)(i + 1 == SG_UART_RX_SIZE ? 0 : i + 1); }
static inline uint8_t next_tx(uint8_t i) { return (uint8_t)(i + 1 == SG_UART_TX_SIZE ? 0 : i + 1); }
static constexpr uint16_t UBRR_VALUE = (uint16_t)(F_CPU / (8UL * SG_BAUD) - 1UL);

static uint8_t rx_buf[SG_UART_RX_SIZE];
static uint8_t tx_buf[SG_UART_TX_SIZE];
static volatile uint8_t rx_head, rx_tail, tx_head, tx_tail;
static volatile uint16_t rx_lost;

ISR(USART0_RX_vect) {
  uint8_t status = UCSR0A;
  uint8_t b = UDR0;
  if (status & _BV(DOR0)) rx_lost = rx_lost + 1;  // hardware overrun: a byte was lost before this one
  uint8_t next = next_rx(rx_head);
  if (next == rx_tail) {
    rx_lost = rx_lost + 1;
    return;
  }
  rx_buf[rx_head] = b;
  rx_head = next;
}

// Moves one byte from the ring to UDR0, or disables itself when the ring is empty. Hand-written: it runs about
// 25 times per millisecond at full telemetry, and the compiler's version saved r0, r1, r25 and RAMPZ it does not need.
ISR(USART0_UDRE_vect, ISR_NAKED) {
  asm volatile(
      "push r24\n\t"
      "in r24, __SREG__\n\t"
      "push r24\n\t"
      "push r30\n\t"
      "push r31\n\t"
      "lds r24, %[tail]\n\t"
      "lds r30, %[head]\n\t"
      "cp r24, r30\n\t"
      "breq 1f\n\t"
      "mov r30, r24\n\t"
      "ldi r31, 0\n\t"
      "subi r30, lo8(-(%[buf]))\n\t"
      "sbci r31, hi8(-(%[buf]))\n\t"
      "ld r30, Z\n\t"
      "sts %[udr], r30\n\t"
      "inc r24\n\t"
      "cpi r24, %[size]\n\t"
      "brne 2f\n\t"
      "clr r24\n\t"
      "2: sts %[tail], r24\n\t"
      "rjmp 3f\n\t"
      "1: lds r24, %[ucsrb]\n\t"
      "andi r24, %[mask]\n\t"
      "sts %[ucsrb], r24\n\t"
      "3: pop r31\n\t"
      "pop r30\n\t"
      "pop r24\n\t"
      "out __SREG__, r24\n\t"
      "pop r24\n\t"
      "reti\n\t" ::[tail] "i"(&tx_tail),
      [head] "i"(&tx_head), [buf] "i"(tx_buf), [udr] "n"(_SFR_MEM_ADDR(UDR0)), [ucsrb] "n"(_SFR_MEM_ADDR(UCSR0B)),
      [size] "n"(SG_UART_TX_SIZE), [mask] "n"((uint8_t)~_BV(UDRIE0)));
}

namespace board_detail {
// 8N1, double speed, RX interrupt on (UDRE interrupt enabled while bytes are queued).
void uart_init() {
  UBRR0 = UBRR_VALUE;
  UCSR0A = _BV(U2X0);
  UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
  UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}
}  // namespace board_detail

namespace platform {

// Free bytes in the transmit ring.
uint16_t uart_tx_free() {
  uint8_t h, t;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { h = tx_head, t = tx_tail; }
  uint16_t used = h >= t ? (uint16_t)(h - t) : (uint16_t)(SG_UART_TX_SIZE - t + h);
  return (uint16_t)(SG_UART_TX_SIZE - 1 - used);
}

// Queues n bytes whole, or nothing.
bool uart_write(const uint8_t* data, uint8_t n) {
  if (uart_tx_free() < n) return false;
  uint8_t h = tx_head;  // only this function moves tx_head
  for (uint8_t i = 0; i < n; ++i) {
    tx_buf[h] = data[i];
    h = next_tx(h);
  }
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    tx_head = h;
    UCSR0B |= _BV(UDRIE0);
  }
  return true;
}

// Takes one received byte.
bool uart_read(uint8_t& byte) {
  uint8_t t = rx_tail;  // only this function moves rx_tail
  if (t == rx_head) return false;
  byte = rx_buf[t];
  rx_tail = next_rx(t);
  return true;
}

// Bytes lost to a full ring or a hardware overrun.
uint16_t uart_rx_overflows() {
  uint16_t v;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { v = rx_lost; }
  return v;
}

}  // namespace platform
