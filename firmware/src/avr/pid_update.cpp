// pid::update on the AVR: the same arithmetic as pid::update_c (core/pid.h, the reference the native tests run),
// hand-written because it runs for every controlled channel every tick and the compiler's version spent most of
// its cycles moving 32-bit values between registers and the stack. Checked against update_c on random inputs
// by firmware/tools/kernel_check (simavr, both versions built for the AVR).
#include <stddef.h>

#include "core/pid.h"

// Register use (avr-gcc ABI): in r24:25 Loop*, r22:23 sp, r20:21 y, r18:19 dy.
// Inside: Z the Loop, r2..r5 base (first the feed-forward input), r24..r27 a product (then the integrator, the sum),
// r22:23 a gain mantissa (MULSU needs r16..r23; the high byte is the zero register once it is used up), r20:21 e,
// r1 the zero register between the multiplies.
static_assert(offsetof(pid::Loop, integral) == 0 && offsetof(pid::Loop, out) == 4 &&
                  offsetof(pid::Loop, gains) == 6 && sizeof(pid::Gains) == 12 && offsetof(pid::Loop, zero) == 18 &&
                  offsetof(pid::Loop, flags) == 20,
              "the kernel reads the loop at fixed offsets");
static_assert(pid::KP == 0 && pid::KI == 1 && pid::KD == 2 && pid::KFF == 3 && pid::DERIVATIVE == 1 &&
                  pid::BIDIRECTIONAL == 2,
              "the kernel's gain and flag numbers");
static_assert(pid::FULL_Q == 0x09C40000L && pid::TERM_MAX == 0x10000000L, "the kernel's constants");

namespace pid {

// One update, as update_c.
__attribute__((naked, noinline, used)) void update_avr(Loop*, uint16_t, uint16_t, int16_t) {
  asm volatile(
      // P = x (signed, XH:XL in r16..r23) * r23:r22, into r27..r24; r23 ends 0, r1 ends 0.
      ".macro SG_MULSU xl, xh\n\t"
      "mul \\xl, r22\n\t"
      "movw r24, r0\n\t"
      "mulsu \\xh, r23\n\t"
      "movw r26, r0\n\t"
      "mul r23, \\xl\n\t"
      "clr r23\n\t"
      "add r25, r0\n\t"
      "adc r26, r1\n\t"
      "adc r27, r23\n\t"
      "mulsu \\xh, r22\n\t"
      "sbc r27, r23\n\t"  // sign of this partial product: extend it into the top byte
      "add r25, r0\n\t"
      "adc r26, r1\n\t"
      "adc r27, r23\n\t"
      "clr r1\n\t"
      ".endm\n\t"
      // P = r3:r2 (unsigned) * r23:r22, into r27..r24; r23 ends 0, r1 ends 0.
      ".macro SG_MULUU\n\t"
      "mul r2, r22\n\t"
      "movw r24, r0\n\t"
      "mul r3, r23\n\t"
      "movw r26, r0\n\t"
      "mul r2, r23\n\t"
      "clr r23\n\t"
      "add r25, r0\n\t"
      "adc r26, r1\n\t"
      "adc r27, r23\n\t"
      "mul r3, r22\n\t"
      "add r25, r0\n\t"
      "adc r26, r1\n\t"
      "adc r27, r23\n\t"
      "clr r1\n\t"
      ".endm\n\t"
      // Signed P * 2^(8 s - 8) saturated at +-2^28 (mul_sat); s in r23. Uses r22.
      ".macro SG_SCALE_S\n\t"
      "cpi r23, 1\n\t"
      "breq 11f\n\t"
      "brlo 10f\n\t"
      "cpi r23, 2\n\t"
      "breq 12f\n\t"
      "cp r24, r1\n\t"  // s = 3: P >= 2^12 -> +max, P <= -2^12 -> -max, else P << 16
      "ldi r22, 0x10\n\t"
      "cpc r25, r22\n\t"
      "cpc r26, r1\n\t"
      "cpc r27, r1\n\t"
      "brge 18f\n\t"
      "ldi r22, 0x01\n\t"
      "cp r24, r22\n\t"
      "ldi r22, 0xF0\n\t"
      "cpc r25, r22\n\t"
      "ldi r22, 0xFF\n\t"
      "cpc r26, r22\n\t"
      "cpc r27, r22\n\t"
      "brlt 19f\n\t"
      "movw r26, r24\n\t"
      "clr r24\n\t"
      "clr r25\n\t"
      "rjmp 17f\n\t"
      "12: tst r27\n\t"  // s = 2: P >= 2^20 -> +max, P <= -2^20 -> -max, else P << 8
      "brne 13f\n\t"
      "cpi r26, 0x10\n\t"  // top byte 0: below 2^20 is in range
      "brsh 18f\n\t"
      "14: mov r27, r26\n\t"
      "mov r26, r25\n\t"
      "mov r25, r24\n\t"
      "clr r24\n\t"
      "rjmp 17f\n\t"
      "13: cpi r27, 0xFF\n\t"  // top byte -1: above -2^20 is in range
      "brne 15f\n\t"
      "cpi r26, 0xF1\n\t"
      "brsh 14b\n\t"
      "cpi r26, 0xF0\n\t"
      "brne 19f\n\t"
      "cp r24, r1\n\t"
      "cpc r25, r1\n\t"
      "brne 14b\n\t"
      "rjmp 19f\n\t"
      "15: tst r27\n\t"  // any other top byte: saturated by its sign
      "brmi 19f\n\t"
      "rjmp 18f\n\t"
      "10: mov r24, r25\n\t"  // s = 0: P >> 8 (arithmetic)
      "mov r25, r26\n\t"
      "mov r26, r27\n\t"
      "clr r27\n\t"
      "sbrc r26, 7\n\t"
      "com r27\n\t"
      "rjmp 17f\n\t"
      "11: cpi r27, 16\n\t"  // s = 1: saturate when the top byte is outside -16..15
      "brge 18f\n\t"
      "cpi r27, 0xF0\n\t"
      "brge 17f\n\t"
      "19: clr r24\n\t"  // -2^28
      "clr r25\n\t"
      "clr r26\n\t"
      "ldi r27, 0xF0\n\t"
      "rjmp 17f\n\t"
      "18: clr r24\n\t"  // +2^28
      "clr r25\n\t"
      "clr r26\n\t"
      "ldi r27, 0x10\n\t"
      "17:\n\t"
      ".endm\n\t"
      // Unsigned P * 2^(8 s - 8) saturated at 2^28 (mul_sat_u); s in r23. Uses r22.
      ".macro SG_SCALE_U\n\t"
      "cpi r23, 1\n\t"
      "breq 11f\n\t"
      "brlo 10f\n\t"
      "cpi r23, 2\n\t"
      "breq 12f\n\t"
      "cp r24, r1\n\t"  // s = 3: P >= 2^12 -> max, else P << 16
      "ldi r22, 0x10\n\t"
      "cpc r25, r22\n\t"
      "cpc r26, r1\n\t"
      "cpc r27, r1\n\t"
      "brsh 18f\n\t"
      "movw r26, r24\n\t"
      "clr r24\n\t"
      "clr r25\n\t"
      "rjmp 17f\n\t"
      "12: cp r24, r1\n\t"  // s = 2: P >= 2^20 -> max, else P << 8
      "cpc r25, r1\n\t"
      "ldi r22, 0x10\n\t"
      "cpc r26, r22\n\t"
      "cpc r27, r1\n\t"
      "brsh 18f\n\t"
      "mov r27, r26\n\t"
      "mov r26, r25\n\t"
      "mov r25, r24\n\t"
      "clr r24\n\t"
      "rjmp 17f\n\t"
      "10: mov r24, r25\n\t"  // s = 0: P >> 8
      "mov r25, r26\n\t"
      "mov r26, r27\n\t"
      "clr r27\n\t"
      "rjmp 17f\n\t"
      "11: ldi r22, 0x01\n\t"  // s = 1: P > 2^28 -> max
      "cp r24, r22\n\t"
      "cpc r25, r1\n\t"
      "cpc r26, r1\n\t"
      "ldi r22, 0x10\n\t"
      "cpc r27, r22\n\t"
      "brlo 17f\n\t"
      "18: clr r24\n\t"
      "clr r25\n\t"
      "clr r26\n\t"
      "ldi r27, 0x10\n\t"
      "17:\n\t"
      ".endm\n\t"
      // Clamps \\a..\\d (low to high byte) to [lo, hi]: hi = FULL_Q; lo = -FULL_Q with BIDIRECTIONAL (r21 bit
      // 1), else 0. Uses r20.
      ".macro SG_CLAMP a, b, c, d\n\t"
      "sbrc \\d, 7\n\t"  // negative: only lo can apply
      "rjmp 34f\n\t"
      "cpi \\d, 0x09\n\t"  // top byte below 9: below hi (\\d is r16..r31)
      "brlt 33f\n\t"
      "ldi r20, 0x01\n\t"  // v >= hi + 1 -> hi
      "cp \\a, r20\n\t"
      "cpc \\b, r1\n\t"
      "ldi r20, 0xC4\n\t"
      "cpc \\c, r20\n\t"
      "ldi r20, 0x09\n\t"
      "cpc \\d, r20\n\t"
      "brlt 33f\n\t"
      "clr \\a\n\t"
      "clr \\b\n\t"
      "ldi r20, 0xC4\n\t"
      "mov \\c, r20\n\t"
      "ldi r20, 0x09\n\t"
      "mov \\d, r20\n\t"
      "rjmp 33f\n\t"
      "34: sbrc r21, 1\n\t"
      "rjmp 32f\n\t"
      "clr \\a\n\t"  // lo = 0
      "clr \\b\n\t"
      "clr \\c\n\t"
      "clr \\d\n\t"
      "rjmp 33f\n\t"
      "32: cpi \\d, 0xF7\n\t"  // top byte -9 or above: above lo
      "brge 33f\n\t"
      "cp \\a, r1\n\t"  // lo = -FULL_Q = 0xF63C0000
      "cpc \\b, r1\n\t"
      "ldi r20, 0x3C\n\t"
      "cpc \\c, r20\n\t"
      "ldi r20, 0xF6\n\t"
      "cpc \\d, r20\n\t"
      "brge 33f\n\t"
      "clr \\a\n\t"
      "clr \\b\n\t"
      "ldi r20, 0x3C\n\t"
      "mov \\c, r20\n\t"
      "ldi r20, 0xF6\n\t"
      "mov \\d, r20\n\t"
      "33:\n\t"
      ".endm\n\t"

      "push r2\n\t"  // the C entry: r2..r5 saved around the core
      "push r3\n\t"
      "push r4\n\t"
      "push r5\n\t"
      "rcall sg_pid_update_core\n\t"
      "pop r5\n\t"
      "pop r4\n\t"
      "pop r3\n\t"
      "pop r2\n\t"
      "ret\n\t"
      ".global sg_pid_update_core\n\t"  // the kernels' entry: r2..r5 are the caller's to save
      "sg_pid_update_core:\n\t"
      "movw r30, r24\n\t"
      "movw r2, r22\n\t"  // sp, for the feed-forward input
      // e = sp - y saturated to int16 (r21:r20)
      "movw r26, r22\n\t"
      "sub r26, r20\n\t"
      "sbc r27, r21\n\t"
      "brcs 2f\n\t"
      "sbrs r27, 7\n\t"  // sp >= y: above 32767 -> 32767
      "rjmp 3f\n\t"
      "ldi r26, 0xFF\n\t"
      "ldi r27, 0x7F\n\t"
      "rjmp 3f\n\t"
      "2: cpi r26, 0x01\n\t"  // sp < y: y - sp >= 32768 (sp - y mod 2^16 <= 0x8000) -> -32768
      "ldi r24, 0x80\n\t"
      "cpc r27, r24\n\t"
      "brsh 3f\n\t"
      "ldi r26, 0x00\n\t"
      "ldi r27, 0x80\n\t"
      "3: movw r20, r26\n\t"
      // base = feed-forward term (0 when kff = 0) of ff = sp > zero ? sp - zero : 0 (r3:r2)
      "ldd r22, Z+12\n\t"
      "ldd r23, Z+13\n\t"
      "cp r22, r1\n\t"
      "cpc r23, r1\n\t"
      "brne 4f\n\t"
      "clr r2\n\t"
      "clr r3\n\t"
      "movw r4, r2\n\t"
      "rjmp 5f\n\t"
      "4: ldd r26, Z+18\n\t"
      "ldd r27, Z+19\n\t"
      "sub r2, r26\n\t"
      "sbc r3, r27\n\t"
      "brcc 1f\n\t"
      "clr r2\n\t"
      "clr r3\n\t"
      "1: SG_MULUU\n\t"
      "ldd r23, Z+17\n\t"
      "SG_SCALE_U\n\t"
      "movw r2, r24\n\t"
      "movw r4, r26\n\t"
      // base += P term
      "5: ldd r22, Z+6\n\t"
      "ldd r23, Z+7\n\t"
      "SG_MULSU r20, r21\n\t"
      "ldd r23, Z+14\n\t"
      "SG_SCALE_S\n\t"
      "add r2, r24\n\t"
      "adc r3, r25\n\t"
      "adc r4, r26\n\t"
      "adc r5, r27\n\t"
      // base -= D term (not on the first step; skipped when kd = 0)
      "ldd r22, Z+20\n\t"
      "sbrs r22, 0\n\t"
      "rjmp 40f\n\t"
      "ldd r22, Z+10\n\t"
      "ldd r23, Z+11\n\t"
      "cp r22, r1\n\t"
      "cpc r23, r1\n\t"
      "brne 50f\n\t"  // (branches reach 64 words: the long skips jump)
      "rjmp 40f\n\t"
      "50: SG_MULSU r18, r19\n\t"
      "ldd r23, Z+16\n\t"
      "SG_SCALE_S\n\t"
      "sub r2, r24\n\t"
      "sbc r3, r25\n\t"
      "sbc r4, r26\n\t"
      "sbc r5, r27\n\t"
      // integrator: trial = integral + I term, taken unless that pushes a saturated output further
      "40: ldd r22, Z+8\n\t"
      "ldd r23, Z+9\n\t"
      "cp r22, r1\n\t"  // ki = 0 or e = 0: nothing to add
      "cpc r23, r1\n\t"
      "breq 52f\n\t"
      "cp r20, r1\n\t"
      "cpc r21, r1\n\t"
      "brne 53f\n\t"
      "52: rjmp 46f\n\t"
      "53: SG_MULSU r20, r21\n\t"
      "ldd r23, Z+15\n\t"
      "SG_SCALE_S\n\t"
      "ld r20, Z\n\t"  // trial (r27..r24)
      "add r24, r20\n\t"
      "ldd r20, Z+1\n\t"
      "adc r25, r20\n\t"
      "ldd r20, Z+2\n\t"
      "adc r26, r20\n\t"
      "ldd r20, Z+3\n\t"
      "adc r27, r20\n\t"
      "movw r18, r24\n\t"  // sum = base + trial (r23:r22:r19:r18)
      "movw r22, r26\n\t"
      "add r18, r2\n\t"
      "adc r19, r3\n\t"
      "adc r22, r4\n\t"
      "adc r23, r5\n\t"
      "sbrc r21, 7\n\t"
      "rjmp 43f\n\t"
      "cpi r23, 0x09\n\t"  // e > 0: integrate unless sum > hi (top byte below 9: below it)
      "brlt 44f\n\t"
      "ldi r20, 0x01\n\t"
      "cp r18, r20\n\t"
      "cpc r19, r1\n\t"
      "ldi r20, 0xC4\n\t"
      "cpc r22, r20\n\t"
      "ldi r20, 0x09\n\t"
      "cpc r23, r20\n\t"
      "brge 46f\n\t"
      "rjmp 44f\n\t"
      "43: ldd r20, Z+20\n\t"  // e < 0: integrate unless sum < lo
      "sbrc r20, 1\n\t"
      "rjmp 45f\n\t"
      "sbrc r23, 7\n\t"
      "rjmp 46f\n\t"
      "rjmp 44f\n\t"
      "45: cpi r23, 0xF7\n\t"  // (top byte -9 or above: above lo)
      "brge 44f\n\t"
      "cp r18, r1\n\t"
      "cpc r19, r1\n\t"
      "ldi r20, 0x3C\n\t"
      "cpc r22, r20\n\t"
      "ldi r20, 0xF6\n\t"
      "cpc r23, r20\n\t"
      "brlt 46f\n\t"
      "rjmp 44f\n\t"
      "46: ld r24, Z\n\t"  // not integrating: the integrator as it was
      "ldd r25, Z+1\n\t"
      "ldd r26, Z+2\n\t"
      "ldd r27, Z+3\n\t"
      "44: ldd r21, Z+20\n\t"  // the flags, for the clamps
      "SG_CLAMP r24, r25, r26, r27\n\t"  // the integrator stays inside the output range
      "st Z, r24\n\t"
      "std Z+1, r25\n\t"
      "std Z+2, r26\n\t"
      "std Z+3, r27\n\t"
      "add r24, r2\n\t"  // out = base + integrator, clamped
      "adc r25, r3\n\t"
      "adc r26, r4\n\t"
      "adc r27, r5\n\t"
      "SG_CLAMP r24, r25, r26, r27\n\t"
      "subi r25, 0xE0\n\t"  // + 0x2000, then Q14 -> units: the top 16 bits << 2 | 2 bits of the byte below
      "sbci r26, 0xFF\n\t"
      "sbci r27, 0xFF\n\t"
      "lsl r25\n\t"
      "rol r26\n\t"
      "rol r27\n\t"
      "lsl r25\n\t"
      "rol r26\n\t"
      "rol r27\n\t"
      "std Z+4, r26\n\t"
      "std Z+5, r27\n\t"
      "ori r21, 1\n\t"  // the next update uses the derivative
      "std Z+20, r21\n\t"
      "ret\n\t"
      ".purgem SG_MULSU\n\t"
      ".purgem SG_MULUU\n\t"
      ".purgem SG_SCALE_S\n\t"
      ".purgem SG_SCALE_U\n\t"
      ".purgem SG_CLAMP\n\t");
}

}  // namespace pid
