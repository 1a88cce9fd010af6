// Interrupt-driven ADC rounds, one per control tick. Each round converts one "extra" input (supply sensor, then
// each potentiometer in turn), then every channel's pressure input, back to back; Timer1's compare B starts it
// at a fixed point of the 1 ms period (ROUND_START), so the pressures are converted just before the next tick
// reads them: each conversion is used once, the sample instants do not jitter against the tick, and the ADC
// interrupts stay out of the control tick's window (with up to 4 channels the round fits between two ticks; a
// tick that starts late, while the round would run, skips the round instead: TIMER1_COMPB below).
// ADC clock 16 MHz / 128 = 125 kHz: 104 us per conversion. Reference AVcc (ratiometric sensors).
// Note: simavr 1.6 returns 0 for ADC8..ADC15 (the potentiometers); POT_DUTY then reads 0 in the emulator.
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "avr/board.h"
#include "avr/board_mega2560.h"
#include "core/config.h"
#include "core/platform.h"

static constexpr uint8_t N_EXTRA = (SG_CHANNELS <= 4 ? 1 : 0) + SG_CHANNELS;  // supply (if free) + pots
// Sample store: A0..A(N-1) pressures (+ A4 supply with <= 4 channels), then A8.. pots; unused inputs read 0.
static constexpr uint8_t N_LOW = SG_CHANNELS <= 4 ? 5 : SG_CHANNELS;
static volatile uint16_t samples[N_LOW + SG_CHANNELS];

// Cycles of one round (13 ADC clocks of 128 cycles per conversion, plus the handler's ~60 cycles from the
// conversion's end to the next start) and the Timer1 count that starts it: the round ends 30 us before the period
// does (with more channels than fit, at 34 us).
static constexpr uint16_t CYCLES_PER_TICK = F_CPU / 1000UL;
static constexpr uint16_t ROUND_CYCLES = (uint16_t)((SG_CHANNELS + 1) * (13 * 128 + 60));
static constexpr uint16_t ROUND_START =
    ROUND_CYCLES + 480 < CYCLES_PER_TICK - 544 ? (uint16_t)(CYCLES_PER_TICK - ROUND_CYCLES - 480) : 544;

// Slot of ADC input in samples, or 0xFF when it is not sampled.
__attribute__((always_inline)) static inline uint8_t slot_of(uint8_t input) {
  if (input < N_LOW) return input;
  if (input >= 8 && input < 8 + SG_CHANNELS) return (uint8_t)(N_LOW + input - 8);
  return 0xFF;
}
static uint8_t slot;         // slot in samples of the input being converted
static uint8_t position;     // 0: the extra input; 1..SG_CHANNELS: pressure input position - 1
static uint8_t extra;        // which extra input the next round converts first

// Extra slot k: with <= 4 channels k = 0 is the supply (A4, slot 4) and k >= 1 pot k - 1 (A8 + k - 1, slot 4 + k);
// with more channels pot k (A8 + k, slot SG_CHANNELS + k).
static constexpr uint8_t EXTRA_SLOT0 = SG_CHANNELS <= 4 ? 4 : SG_CHANNELS;
static_assert(N_LOW + SG_CHANNELS == EXTRA_SLOT0 + N_EXTRA, "extra slots follow the pressure slots");
static_assert(SG_ADC_SUPPLY == 4 && SG_ADC_POT(0) == 8 && SG_ADC_PRESSURE(1) == 1, "the ISR assumes this pin map");

// Starts the round prepared by the ADC handler (its first input is selected already), unless a control tick is
// due or running (it started late: the round would land in it): then this period has no round and the next tick
// reads the last one's samples again, 1 ms older.
ISR(TIMER1_COMPB_vect) {
  if (!(SG_TICK_BUSY & _BV(SG_TICK_BUSY_BIT))) ADCSRA |= _BV(ADSC);
}

// Stores the conversion and starts the round's next input; after the last one selects the next round's extra
// input (the supply or a potentiometer: the round's first) and leaves it for Timer1's compare B to start.
ISR(ADC_vect) {
  samples[slot] = ADC;  // ADCL first: it locks ADCH until ADCH is read
  const uint8_t p = position;
  if (p < SG_CHANNELS) {  // next: pressure input p (slot = input)
    position = (uint8_t)(p + 1);
    slot = p;
    ADCSRB = 0;
    ADMUX = (uint8_t)(_BV(REFS0) | p);
    ADCSRA |= _BV(ADSC);
    return;
  }
  position = 0;  // the round is done: the next one starts with extra slot k
  const uint8_t k = extra;
  extra = (uint8_t)(k + 1 >= N_EXTRA ? 0 : k + 1);
  slot = (uint8_t)(EXTRA_SLOT0 + k);
  if (SG_CHANNELS <= 4 && k == 0) {  // the supply sensor, A4
    ADCSRB = 0;
    ADMUX = (uint8_t)(_BV(REFS0) | SG_ADC_SUPPLY);
  } else {  // potentiometer k (k - 1 with the supply in slot 0): A8 + that
    ADCSRB = _BV(MUX5);
    ADMUX = (uint8_t)(_BV(REFS0) | (SG_CHANNELS <= 4 ? k - 1 : k));
  }
}

namespace board_detail {
// ADC on, interrupt on, prescaler 128; the first round (extra input 0: the supply, or pot 0) selected, and
// Timer1's compare B set to start a round every period (after tick_timer_init).
void adc_init() {
  DIDR0 = (uint8_t)((1u << (SG_CHANNELS + (SG_CHANNELS <= 4 ? 1 : 0))) - 1u);  // digital buffers off on used inputs
  ADCSRA = _BV(ADEN) | _BV(ADIE) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);
  position = 0;
  extra = N_EXTRA > 1 ? 1 : 0;
  slot = EXTRA_SLOT0;
  ADCSRB = SG_CHANNELS <= 4 ? 0 : _BV(MUX5);
  ADMUX = (uint8_t)(_BV(REFS0) | (SG_CHANNELS <= 4 ? SG_ADC_SUPPLY : 0));
  OCR1B = ROUND_START;
  TIMSK1 |= _BV(OCIE1B);
}
}  // namespace board_detail

namespace platform {
// Latest conversion of input index.
uint16_t adc_raw(uint8_t index) {
  uint8_t s = slot_of(index);
  if (s == 0xFF) return 0;
  uint16_t v;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { v = samples[s]; }
  return v;
}

// Latest conversions of inputs 0..n-1 (n <= N_LOW: the pressure and supply inputs), under one interrupt-disable.
void adc_raw_block(uint16_t* dst, uint8_t n) {
  const volatile uint16_t* src = samples;
  if (n > N_LOW) n = N_LOW;  // only the low inputs are stored contiguously
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    for (uint8_t i = 0; i < n; ++i) dst[i] = src[i];
  }
}
}  // namespace platform
