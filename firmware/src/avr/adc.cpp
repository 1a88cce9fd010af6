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
static uint8_t current;      // input being converted
static uint8_t position;     // 0..SG_CHANNELS-1: pressure inputs; SG_CHANNELS: the extra slot
static uint8_t extra;        // which extra input the extra slot converts next

// ADC input of extra slot k.
__attribute__((always_inline)) static inline uint8_t extra_input(uint8_t k) {
  if (SG_CHANNELS <= 4) return k == 0 ? SG_ADC_SUPPLY : (uint8_t)SG_ADC_POT(k - 1);
  return (uint8_t)SG_ADC_POT(k);
}

// Selects input and starts its conversion.
__attribute__((always_inline)) static inline void start_conversion(uint8_t input) {
  current = input;
  ADMUX = (uint8_t)(_BV(REFS0) | (input & 0x07));
  if (input & 0x08) ADCSRB |= _BV(MUX5); else ADCSRB &= (uint8_t)~_BV(MUX5);
  ADCSRA |= _BV(ADSC);
}

ISR(ADC_vect) {
  uint8_t lo = ADCL;  // ADCL first: it locks ADCH until ADCH is read
  uint8_t hi = ADCH;
  samples[slot_of(current)] = (uint16_t)(lo | ((uint16_t)hi << 8));
  uint8_t next;
  if (++position > SG_CHANNELS) position = 0;
  if (position < SG_CHANNELS) {
    next = (uint8_t)SG_ADC_PRESSURE(position);
  } else {
    next = extra_input(extra);
    if (++extra >= N_EXTRA) extra = 0;
  }
  start_conversion(next);
}

namespace board_detail {
// ADC on, interrupt on, prescaler 128, first conversion of channel 0 started.
void adc_init() {
  DIDR0 = (uint8_t)((1u << (SG_CHANNELS + (SG_CHANNELS <= 4 ? 1 : 0))) - 1u);  // digital buffers off on used inputs
  ADCSRB = 0;
  ADCSRA = _BV(ADEN) | _BV(ADIE) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);
  position = 0;
  extra = 0;
  start_conversion(SG_ADC_PRESSURE(0));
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
