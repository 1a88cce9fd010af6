// Interrupt-driven ADC round robin. Each round converts every channel's pressure input, then one "extra" input
// (supply sensor, then each potentiometer in turn), so pressures are sampled most often.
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

// Slot of ADC input in samples, or 0xFF when it is not sampled.
__attribute__((always_inline)) static inline uint8_t slot_of(uint8_t input) {
  if (input < N_LOW) return input;
  if (input >= 8 && input < 8 + SG_CHANNELS) return (uint8_t)(N_LOW + input - 8);
  return 0xFF;
}
static uint8_t slot2;        // byte offset in samples of the input being converted
static uint8_t position;     // 0..SG_CHANNELS-1: pressure inputs; SG_CHANNELS: the extra slot
static uint8_t extra;        // which extra input the extra slot converts next

// Extra slot k: with <= 4 channels k = 0 is the supply (A4, slot 4) and k >= 1 pot k - 1 (A8 + k - 1, slot 4 + k);
// with more channels pot k (A8 + k, slot SG_CHANNELS + k).
static constexpr uint8_t EXTRA_SLOT0 = SG_CHANNELS <= 4 ? 4 : SG_CHANNELS;
static constexpr uint8_t EXTRA_MUX0 = SG_CHANNELS <= 4 ? 0xFF : 0;  // ADMUX low bits of pot k are k + this
static_assert(N_LOW + SG_CHANNELS == EXTRA_SLOT0 + N_EXTRA, "extra slots follow the pressure slots");
static_assert(SG_ADC_SUPPLY == 4 && SG_ADC_POT(0) == 8 && SG_ADC_PRESSURE(1) == 1, "the ISR assumes this pin map");

// Stores the conversion, selects the next input of the round robin and starts it. Hand-written: it lands in the
// control tick's window 2 to 3 times per tick, and the compiler's version took about twice the cycles.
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
      "inc r24\n\t"
      "cpi r24, %[ch] + 1\n\t"
      "brlo 1f\n\t"
      "clr r24\n\t"
      "1: sts %[pos], r24\n\t"
      "cpi r24, %[ch]\n\t"
      "brsh 2f\n\t"
      "mov r25, r24\n\t"  // pressure input `position`: slot = input
      "lsl r24\n\t"
      "sts %[slot2], r24\n\t"
      "clr r24\n\t"
      "rjmp 4f\n\t"
      "2: lds r25, %[extra]\n\t"  // extra slot k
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
      "lds r24, %[adcsra]\n\t"
      "ori r24, %[adsc]\n\t"
      "sts %[adcsra], r24\n\t"
      "pop r31\n\t"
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
// ADC on, interrupt on, prescaler 128, first conversion of channel 0 started.
void adc_init() {
  DIDR0 = (uint8_t)((1u << (SG_CHANNELS + (SG_CHANNELS <= 4 ? 1 : 0))) - 1u);  // digital buffers off on used inputs
  ADCSRB = 0;
  ADCSRA = _BV(ADEN) | _BV(ADIE) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);
  position = 0;
  extra = 0;
  slot2 = 0;
  ADMUX = (uint8_t)(_BV(REFS0) | SG_ADC_PRESSURE(0));
  ADCSRA |= _BV(ADSC);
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
