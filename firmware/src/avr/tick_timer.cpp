// Timer1 in CTC mode at prescaler 1: compare match every 16000 cycles = 1 kHz. The ISR only counts milliseconds
// and counts the tick as pending (a flag that remembers how often it was raised, so a main loop held up by a slow
// command, e.g. settings being re-derived, runs the missed ticks late instead of losing them); TCNT1 gives
// microseconds between ticks and the cycle count of the control tick.
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "avr/board.h"
#include "avr/board_mega2560.h"
#include "core/platform.h"

static constexpr uint16_t CYCLES_PER_TICK = F_CPU / 1000UL;  // 16000
static volatile uint32_t ms_count;
static volatile uint8_t tick_pending;
static uint16_t tick_start_tcnt;
static uint8_t tick_start_ms;
static uint16_t last_tick_cycles;

// Counts the millisecond and the tick as pending, and marks a tick busy.
ISR(TIMER1_COMPA_vect) {
  ms_count = ms_count + 1;
  uint8_t p = tick_pending;
  if (p != 0xFF) tick_pending = (uint8_t)(p + 1);
  SG_TICK_BUSY |= _BV(SG_TICK_BUSY_BIT);  // until the last pending tick has run (tick_marker)
}

namespace board_detail {
// Timer1: CTC (WGM 4), TOP = OCR1A = 15999, clock = F_CPU.
void tick_timer_init() {
  TCCR1A = 0;
  TCCR1B = 0;
  TCNT1 = 0;
  OCR1A = CYCLES_PER_TICK - 1;
  TIMSK1 = _BV(OCIE1A);
  TCCR1B = _BV(WGM12) | _BV(CS10);
}
}  // namespace board_detail

namespace board {
// True once per fired tick (takes one pending tick).
bool take_tick() {
  if (!tick_pending) return false;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { tick_pending = (uint8_t)(tick_pending - 1); }
  return true;
}
}  // namespace board

namespace platform {

// Microseconds since boot: milliseconds from the ISR plus TCNT1 / 16, with a pending compare accounted for.
uint32_t micros() {
  uint32_t m;
  uint16_t t;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    m = ms_count;
    t = TCNT1;
    if ((TIFR1 & _BV(OCF1A)) && t < CYCLES_PER_TICK / 2) ++m;
  }
  return m * 1000UL + t / (F_CPU / 1000000UL);
}

// GPIOR0 marks the tick for the emulator's cycle instrument; TCNT1 (one count per cycle) measures it on chip.
void tick_marker(bool in_tick) {
  uint16_t t;
  uint8_t m;
  if (!in_tick) SG_TICK_MARK = 0;  // the instrument's window closes first; the arithmetic below is not the tick's
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    t = TCNT1;
    m = (uint8_t)ms_count;
    if ((TIFR1 & _BV(OCF1A)) && t < CYCLES_PER_TICK / 2) ++m;
    if (!in_tick && tick_pending == 0) SG_TICK_BUSY &= (uint8_t)~_BV(SG_TICK_BUSY_BIT);
  }
  if (in_tick) {
    tick_start_tcnt = t;
    tick_start_ms = m;
    SG_TICK_MARK = 1;
  } else {
    uint32_t c = (uint32_t)(uint8_t)(m - tick_start_ms) * CYCLES_PER_TICK + t - tick_start_tcnt;
    last_tick_cycles = c > 0xFFFFUL ? 0xFFFF : (uint16_t)c;
  }
}

// Cycles of the last control tick.
uint16_t tick_cycles() { return last_tick_cycles; }

// True while a fired tick has not been taken.
bool tick_due() { return tick_pending != 0; }

}  // namespace platform
