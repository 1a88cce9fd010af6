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

// Cycles of one round (13 ADC clocks of 128 cycles per conversion, plus the handlers' latency) and the Timer1
// count that starts it: the round ends 30 us before the period does (with more channels than fit, at 34 us).
static constexpr uint16_t CYCLES_PER_TICK = F_CPU / 1000UL;
static constexpr uint16_t ROUND_CYCLES = (uint16_t)((SG_CHANNELS + 1) * (13 * 128 + 40));
static constexpr uint16_t ROUND_START =
    ROUND_CYCLES + 480 < CYCLES_PER_TICK - 544 ? (uint16_t)(CYCLES_PER_TICK - ROUND_CYCLES - 480) : 544;

// Slot of ADC input in samples, or 0xFF when it is not sampled.
__attribute__((always_inline)) static inline uint8_t slot_of(uint8_t input) {
  if (input < N_LOW) return input;
  if (input >= 8 && input < 8 + SG_CHANNELS) return (uint8_t)(N_LOW + input - 8);
  return 0xFF;
}
static uint8_t slot2;        // byte offset in samples of the input being converted
static uint8_t position;     // 0: the extra input; 1..SG_CHANNELS: pressure input position - 1
static uint8_t extra;        // which extra input the next round converts first

// Extra slot k: with <= 4 channels k = 0 is the supply (A4, slot 4) and k >= 1 pot k - 1 (A8 + k - 1, slot 4 + k);
// with more channels pot k (A8 + k, slot SG_CHANNELS + k).
static constexpr uint8_t EXTRA_SLOT0 = SG_CHANNELS <= 4 ? 4 : SG_CHANNELS;
static constexpr uint8_t EXTRA_MUX0 = SG_CHANNELS <= 4 ? 0xFF : 0;  // ADMUX low bits of pot k are k + this
static_assert(N_LOW + SG_CHANNELS == EXTRA_SLOT0 + N_EXTRA, "extra slots follow the pressure slots");
static_assert(SG_ADC_SUPPLY == 4 && SG_ADC_POT(0) == 8 && SG_ADC_PRESSURE(1) == 1, "the ISR assumes this pin map");

// Starts the round prepared by the ADC handler (its first input is selected already), unless a control tick is
// due or running (it started late: the round would land in it): then this period has no round and the next tick
// reads the last one's samples again, 1 ms older.
ISR(TIMER1_COMPB_vect, ISR_NAKED) {
  asm volatile(
      "push r24\n\t"
      "in r24, __SREG__\n\t"
      "push r24\n\t"
      "in r24, %[busy]\n\t"
      "sbrc r24, %[bit]\n\t"
      "rjmp 1f\n\t"
      "lds r24, %[adcsra]\n\t"
      "ori r24, %[adsc]\n\t"
      "sts %[adcsra], r24\n\t"
      "1: pop r24\n\t"
      "out __SREG__, r24\n\t"
      "pop r24\n\t"
      "reti\n\t" ::[busy] "I"(_SFR_IO_ADDR(SG_TICK_BUSY)),
      [bit] "I"(SG_TICK_BUSY_BIT), [adcsra] "n"(_SFR_MEM_ADDR(ADCSRA)), [adsc] "n"(_BV(ADSC)));
}

// Stores the conversion and starts the round's next input; after the last one selects the next round's extra
// input (the supply or a potentiometer: the round's first) and leaves it for Timer1's compare B to start.
// Hand-written: the compiler's version took about twice the cycles.
ISR(ADC_vect, ISR_NAKED) {
  asm volatile(
      "push r24\n\t"
      "in r24, __SREG__\n\t"
      "push r24\n\t"
      "push r25\n\t"
      "push r30\n\t"
      "push r31\n\t"
      "lds r30, %[slot2]\n\t"
      "ldi r31, 0\n\t"
      "subi r30, lo8(-(%[samples]))\n\t"
      "sbci r31, hi8(-(%[samples]))\n\t"
      "lds r24, %[adcl]\n\t"  // ADCL first: it locks ADCH until ADCH is read
      "lds r25, %[adch]\n\t"
      "st Z, r24\n\t"
      "std Z+1, r25\n\t"
      "lds r24, %[pos]\n\t"
      "cpi r24, %[ch]\n\t"
      "brsh 2f\n\t"
      "mov r25, r24\n\t"  // next: pressure input `position` (slot = input), as position + 1
      "inc r24\n\t"
      "sts %[pos], r24\n\t"
      "mov r24, r25\n\t"
      "lsl r24\n\t"
      "sts %[slot2], r24\n\t"
      "clr r24\n\t"
      "sts %[adcsrb], r24\n\t"
      "ori r25, %[refs]\n\t"
      "sts %[admux], r25\n\t"
      "lds r24, %[adcsra]\n\t"
      "ori r24, %[adsc]\n\t"
      "sts %[adcsra], r24\n\t"
      "rjmp 5f\n\t"
      "2: clr r24\n\t"  // the round is done: the next one starts with extra slot k
      "sts %[pos], r24\n\t"
      "lds r25, %[extra]\n\t"
      "mov r24, r25\n\t"
      "inc r24\n\t"
      "cpi r24, %[nextra]\n\t"
      "brlo 3f\n\t"
      "clr r24\n\t"
      "3: sts %[extra], r24\n\t"
      "mov r24, r25\n\t"
      "subi r24, lo8(-(%[slot0]))\n\t"
      "lsl r24\n\t"
      "sts %[slot2], r24\n\t"
      "ldi r24, %[mux5]\n\t"
      "subi r25, lo8(-(%[mux0]))\n\t"  // ADMUX bits of pot k (<= 4 channels: k - 1; k = 0 is the supply, A4)
      "brcc 4f\n\t"
      "ldi r25, 4\n\t"
      "clr r24\n\t"
      "4: sts %[adcsrb], r24\n\t"
      "ori r25, %[refs]\n\t"
      "sts %[admux], r25\n\t"
      "5: pop r31\n\t"
      "pop r30\n\t"
      "pop r25\n\t"
      "pop r24\n\t"
      "out __SREG__, r24\n\t"
      "pop r24\n\t"
      "reti\n\t" ::[slot2] "i"(&slot2),
      [samples] "i"(samples), [adcl] "n"(_SFR_MEM_ADDR(ADCL)), [adch] "n"(_SFR_MEM_ADDR(ADCH)), [pos] "i"(&position),
      [extra] "i"(&extra), [ch] "n"(SG_CHANNELS), [nextra] "n"(N_EXTRA), [slot0] "n"(EXTRA_SLOT0),
      [mux5] "n"(_BV(MUX5)), [mux0] "n"(EXTRA_MUX0), [adcsrb] "n"(_SFR_MEM_ADDR(ADCSRB)),
      [refs] "n"(_BV(REFS0)), [admux] "n"(_SFR_MEM_ADDR(ADMUX)), [adcsra] "n"(_SFR_MEM_ADDR(ADCSRA)),
      [adsc] "n"(_BV(ADSC)));
}

namespace board_detail {
// ADC on, interrupt on, prescaler 128; the first round (extra input 0: the supply, or pot 0) selected, and
// Timer1's compare B set to start a round every period (after tick_timer_init).
void adc_init() {
  DIDR0 = (uint8_t)((1u << (SG_CHANNELS + (SG_CHANNELS <= 4 ? 1 : 0))) - 1u);  // digital buffers off on used inputs
  ADCSRA = _BV(ADEN) | _BV(ADIE) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);
  position = 0;
  extra = N_EXTRA > 1 ? 1 : 0;
  slot2 = (uint8_t)(2 * EXTRA_SLOT0);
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
