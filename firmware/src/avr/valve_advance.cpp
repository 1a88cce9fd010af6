// valve::Driver::step on the AVR (core/valve_pwm.h holds the reference the native tests run: latch, advance_c):
// every coil runs it every tick, and every coil latches its on-time on the same tick. Checked against the
// reference by firmware/tools/kernel_check (simavr).
#include <stddef.h>

#include "core/valve_pwm.h"

namespace valve {

static_assert(offsetof(Timing, period) == 0 && offsetof(Timing, min_pulse) == 2 && offsetof(Timing, scale) == 8 &&
                  offsetof(Timing, min8) == 10 && offsetof(Timing, hit8) == 11 && offsetof(Timing, hold8) == 12,
              "step_avr reads the timing at fixed offsets");
static_assert(sizeof(Driver) == 5, "step_avr reads a coil's state at fixed offsets");

// One tick of coil d (Driver::step: at the start of a period the on-time on_ticks_fast(duty) is latched, then
// advance_c; d->on_ticks_ +0, hold_acc_ +2, since_ +3, on_ +4).
bool step_avr(Driver* d, uint16_t duty) {
  uint8_t r;
  uint16_t on, dc;
  asm volatile(
      "lds r26, %[phase]\n\t"  // period start: latch the on-time
      "lds r27, %[phase]+1\n\t"
      "sbiw r26, 0\n\t"
      "breq 20f\n\t"
      "rjmp 30f\n\t"
      "20: clr %A[on]\n\t"  // duty 0: no on-time; full duty (or more): the whole period (what the arithmetic gives)
      "clr %B[on]\n\t"
      "cp %A[duty], __zero_reg__\n\t"
      "cpc %B[duty], __zero_reg__\n\t"
      "brne 28f\n\t"  // (branches reach 64 words: the long skips jump)
      "rjmp 27f\n\t"
      "28: lds %A[on], %[t]\n\t"
      "lds %B[on], %[t]+1\n\t"
      "cpi %A[duty], lo8(%[full])\n\t"
      "ldi r25, hi8(%[full])\n\t"
      "cpc %B[duty], r25\n\t"
      "brlo 29f\n\t"
      "rjmp 27f\n\t"
      "29: movw %A[dc], %A[duty]\n\t"
      "21: lds r24, %[t]+8\n\t"  // duty * scale: bytes 1..3 (byte 0 cannot carry into the rounding)
      "lds r25, %[t]+9\n\t"
      "clr r27\n\t"
      "mul %A[dc], r24\n\t"
      "mov r26, r1\n\t"
      "mul %B[dc], r25\n\t"
      "movw %A[on], r0\n\t"
      "mul %A[dc], r25\n\t"
      "add r26, r0\n\t"
      "adc %A[on], r1\n\t"
      "adc %B[on], r27\n\t"
      "mul %B[dc], r24\n\t"
      "add r26, r0\n\t"
      "adc %A[on], r1\n\t"
      "adc %B[on], r27\n\t"
      "clr r1\n\t"
      "sbrs r26, 7\n\t"  // + 0x8000: round
      "rjmp 22f\n\t"
      "subi %A[on], 0xFF\n\t"
      "sbci %B[on], 0xFF\n\t"
      "22: lds r24, %[t]\n\t"  // period
      "lds r25, %[t]+1\n\t"
      "cp r24, %A[on]\n\t"
      "cpc r25, %B[on]\n\t"
      "brsh 23f\n\t"
      "movw %A[on], r24\n\t"
      "23: lds r26, %[t]+2\n\t"  // min_pulse
      "lds r27, %[t]+3\n\t"
      "cp %A[on], __zero_reg__\n\t"  // 0 < on < min_pulse -> min_pulse when 2 on >= min_pulse, else 0
      "cpc %B[on], __zero_reg__\n\t"
      "breq 25f\n\t"
      "cp %A[on], r26\n\t"
      "cpc %B[on], r27\n\t"
      "brsh 25f\n\t"
      "movw %A[dc], %A[on]\n\t"
      "lsl %A[dc]\n\t"
      "rol %B[dc]\n\t"
      "movw %A[on], r26\n\t"
      "cp %A[dc], r26\n\t"
      "cpc %B[dc], r27\n\t"
      "brsh 25f\n\t"
      "clr %A[on]\n\t"
      "clr %B[on]\n\t"
      "25: movw %A[dc], r24\n\t"  // off = period - on; 0 < off < min_pulse -> period - min_pulse or period
      "sub %A[dc], %A[on]\n\t"
      "sbc %B[dc], %B[on]\n\t"
      "breq 27f\n\t"
      "cp %A[dc], r26\n\t"
      "cpc %B[dc], r27\n\t"
      "brsh 27f\n\t"
      "lsl %A[dc]\n\t"
      "rol %B[dc]\n\t"
      "movw %A[on], r24\n\t"
      "cp %A[dc], r26\n\t"
      "cpc %B[dc], r27\n\t"
      "brlo 27f\n\t"
      "sub %A[on], r26\n\t"
      "sbc %B[on], r27\n\t"
      "27: st Z, %A[on]\n\t"
      "std Z+1, %B[on]\n\t"
      "clr r26\n\t"  // phase 0
      "clr r27\n\t"
      "30: ldi %[r], 0\n\t"  // want: 0 for duty 0, 1 for full duty, else phase < on-time
      "cp %A[duty], __zero_reg__\n\t"
      "cpc %B[duty], __zero_reg__\n\t"
      "breq 2f\n\t"
      "ldi %[r], 1\n\t"
      "cpi %A[duty], lo8(%[full])\n\t"
      "ldi r25, hi8(%[full])\n\t"
      "cpc %B[duty], r25\n\t"
      "brsh 2f\n\t"
      "ld r18, Z\n\t"
      "ldd r19, Z+1\n\t"
      "cp r26, r18\n\t"
      "cpc r27, r19\n\t"
      "brlo 2f\n\t"
      "ldi %[r], 0\n\t"
      "2: ldd r25, Z+3\n\t"  // since
      "ldd r18, Z+4\n\t"     // on
      "cp %[r], r18\n\t"
      "breq 3f\n\t"
      "lds r19, %[t]+10\n\t"  // a change only after min_pulse ticks (min8)
      "cp r25, r19\n\t"
      "brlo 3f\n\t"
      "std Z+4, %[r]\n\t"
      "mov r18, %[r]\n\t"
      "clr r25\n\t"
      "std Z+2, __zero_reg__\n\t"
      "3: cpi r25, 0x7F\n\t"
      "breq 4f\n\t"
      "inc r25\n\t"
      "4: std Z+3, r25\n\t"
      "ldi %[r], 0\n\t"
      "tst r18\n\t"
      "breq 6f\n\t"
      "ldi %[r], 1\n\t"
      "lds r19, %[t]+12\n\t"  // hold duty chopped? (hold8)
      "tst r19\n\t"
      "breq 6f\n\t"
      "lds r18, %[t]+11\n\t"  // still inside the hit time (hit8)
      "cp r18, r25\n\t"
      "brsh 6f\n\t"
      "ldd r18, Z+2\n\t"  // sigma-delta: drive on the accumulator's carry
      "add r18, r19\n\t"
      "std Z+2, r18\n\t"
      "brcs 6f\n\t"
      "ldi %[r], 0\n\t"
      "6:\n\t"
      : [r] "=&d"(r), "+z"(d), [on] "=&r"(on), [dc] "=&d"(dc)
      : [duty] "d"(duty), [phase] "i"(&detail::phase), [t] "i"(&detail::t), [full] "n"(DUTY_FULL)
      : "r18", "r19", "r24", "r25", "r26", "r27", "memory");
  return r;
}

}  // namespace valve
