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
static constexpr uint16_t UBRR_VALUE = (uint16_t)(F_CPU / (8UL * SG_BAUD) - 1UL);

static uint8_t rx_buf[SG_UART_RX_SIZE];
static uint8_t tx_buf[SG_UART_TX_SIZE];
static volatile uint8_t rx_head, rx_tail, tx_head;  // the tx tail is SG_UART_TX_TAIL (GPIOR2)
static volatile uint16_t rx_lost;

// Stores one received byte in the ring (counting a hardware overrun or a full ring as lost). Hand-written like the
// UDRE handler: command bytes land in the control tick's window, and the compiler's version saved r0, r1, r18 and
// RAMPZ it does not need (~50 cycles with the entry and reti instead of ~85). The byte goes into the slot at the
// head first (the ring keeps that slot free); the head moves on only when the ring is not full. With the
// compiler's RX and UDRE handlers the worst tick built from its parts (docs/firmware.md) would exceed the budget.
// Checked by firmware/tools/kernel_check (uart_check_avr.cpp) with the UDRE handler.
ISR(USART0_RX_vect, ISR_NAKED) {
  asm volatile(
      "push r24\n\t"
      "in r24, __SREG__\n\t"
      "push r24\n\t"
      "push r30\n\t"
      "push r31\n\t"
      "lds r24, %[ucsra]\n\t"  // status first, then the byte
      "sbrc r24, %[dor]\n\t"
      "rjmp 5f\n\t"
      "1: lds r30, %[head]\n\t"
      "ldi r31, 0\n\t"
      "subi r30, lo8(-(%[buf]))\n\t"
      "sbci r31, hi8(-(%[buf]))\n\t"
      "lds r24, %[udr]\n\t"
      "st Z, r24\n\t"
      "lds r24, %[head]\n\t"
      "inc r24\n\t"
      "cpi r24, %[size]\n\t"
      "brne 2f\n\t"
      "clr r24\n\t"
      "2: lds r30, %[tail]\n\t"
      "cp r30, r24\n\t"
      "breq 6f\n\t"
      "sts %[head], r24\n\t"
      "3: pop r31\n\t"
      "pop r30\n\t"
      "pop r24\n\t"
      "out __SREG__, r24\n\t"
      "pop r24\n\t"
      "reti\n\t"
      "5: lds r30, %[lost]\n\t"  // hardware overrun: a byte was lost before this one
      "lds r31, %[lost]+1\n\t"
      "adiw r30, 1\n\t"
      "sts %[lost]+1, r31\n\t"
      "sts %[lost], r30\n\t"
      "rjmp 1b\n\t"
      "6: lds r30, %[lost]\n\t"  // ring full: the byte is lost
      "lds r31, %[lost]+1\n\t"
      "adiw r30, 1\n\t"
      "sts %[lost]+1, r31\n\t"
      "sts %[lost], r30\n\t"
      "rjmp 3b\n\t" ::[ucsra] "n"(_SFR_MEM_ADDR(UCSR0A)),
      [udr] "n"(_SFR_MEM_ADDR(UDR0)), [dor] "n"(DOR0), [lost] "i"(&rx_lost), [head] "i"(&rx_head),
      [tail] "i"(&rx_tail), [buf] "i"(rx_buf), [size] "n"(SG_UART_RX_SIZE));
}

// Moves one byte from the ring to UDR0, or disables itself when the ring is empty. Hand-written: it runs about
// 25 times per millisecond at full telemetry, and the compiler's version saved r0, r1, r24, r25 and RAMPZ it does
// not need; this one saves only SREG and Z, and keeps the ring's tail in GPIOR2 (`in`/`out`, one cycle each:
// ~45 cycles with the entry and reti).
ISR(USART0_UDRE_vect, ISR_NAKED) {
  asm volatile(
      "push r30\n\t"
      "in r30, __SREG__\n\t"
      "push r30\n\t"
      "push r31\n\t"
      "in r30, %[tail]\n\t"
      "lds r31, %[head]\n\t"
      "cp r30, r31\n\t"
      "breq 1f\n\t"
      "ldi r31, 0\n\t"
      "subi r30, lo8(-(%[buf]))\n\t"
      "sbci r31, hi8(-(%[buf]))\n\t"
      "ld r30, Z\n\t"
      "sts %[udr], r30\n\t"
      "in r30, %[tail]\n\t"
      "inc r30\n\t"
      "cpi r30, %[size]\n\t"
      "brne 2f\n\t"
      "clr r30\n\t"
      "2: out %[tail], r30\n\t"
      "3: pop r31\n\t"
      "pop r30\n\t"
      "out __SREG__, r30\n\t"
      "pop r30\n\t"
      "reti\n\t"
      "1: lds r30, %[ucsrb]\n\t"  // empty: no more UDRE interrupts until uart_write queues bytes
      "andi r30, %[mask]\n\t"
      "sts %[ucsrb], r30\n\t"
      "rjmp 3b\n\t" ::[tail] "I"(_SFR_IO_ADDR(SG_UART_TX_TAIL)),
      [head] "i"(&tx_head), [buf] "i"(tx_buf), [udr] "n"(_SFR_MEM_ADDR(UDR0)), [ucsrb] "n"(_SFR_MEM_ADDR(UCSR0B)),
      [size] "n"(SG_UART_TX_SIZE), [mask] "n"((uint8_t)~_BV(UDRIE0)));
}

namespace board_detail {
// 8N1, double speed, RX interrupt on (UDRE interrupt enabled while bytes are queued).
void uart_init() {
  SG_UART_TX_TAIL = 0;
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
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { h = tx_head, t = SG_UART_TX_TAIL; }
  uint16_t used = h >= t ? (uint16_t)(h - t) : (uint16_t)(SG_UART_TX_SIZE - t + h);
  return (uint16_t)(SG_UART_TX_SIZE - 1 - used);
}

// Copies n bytes (n may be 0): a counted loop with pointers, ~10 cycles a byte.
static inline void copy(uint8_t* d, const uint8_t* s, uint8_t n) {
  for (; n; --n) *d++ = *s++;
}

// Queues n bytes whole, or nothing.
bool uart_write(const uint8_t* data, uint8_t n) {
  if (uart_tx_free() < n) return false;
  uint8_t h = tx_head;  // only this function moves tx_head
  uint8_t room = (uint8_t)(SG_UART_TX_SIZE - h);  // slots up to the ring's end
  if (n < room) {
    copy(tx_buf + h, data, n);
    h = (uint8_t)(h + n);
  } else {  // the run wraps (or ends exactly at the ring's end)
    copy(tx_buf + h, data, room);
    copy(tx_buf, data + room, (uint8_t)(n - room));
    h = (uint8_t)(n - room);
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

// True while the receive ring holds a byte.
bool uart_rx_pending() { return rx_tail != rx_head; }

// Bytes lost to a full ring or a hardware overrun.
uint16_t uart_rx_overflows() {
  uint16_t v;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { v = rx_lost; }
  return v;
}

}  // namespace platform
