// 16x16 -> 32-bit multiplies on the hardware MUL, inline (core/mul16.h includes this on the AVR; the host gets
// the portable C there). About 18 cycles each, no call and no clobbered call-used registers (avr-libc's
// __umulhisi3 / __usmulhisi3 cost a call and pin their operands to r18..r27): the PID update, the sensor filter
// and the valve on-time multiply in every tick. firmware/tools/kernel_check compares them with the compiler's
// products bit for bit (tests/firmware/test_avr_kernels.py).
#pragma once
#include <stdint.h>

namespace mul16 {

// a * b, both unsigned.
__attribute__((always_inline)) static inline uint32_t uu(uint16_t a, uint16_t b) {
  uint32_t r;
  uint8_t z;
  asm("clr %[z]\n\t"
      "mul %A[a], %A[b]\n\t"
      "movw %A[r], r0\n\t"
      "mul %B[a], %B[b]\n\t"
      "movw %C[r], r0\n\t"
      "mul %B[a], %A[b]\n\t"
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "mul %A[a], %B[b]\n\t"
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "clr r1"
      : [r] "=&r"(r), [z] "=&r"(z)
      : [a] "r"(a), [b] "r"(b));
  return r;
}

// a * b for a 16-bit a and an 8-bit b (24 significant bits).
__attribute__((always_inline)) static inline uint32_t u8(uint16_t a, uint8_t b) {
  uint32_t r;
  asm("mul %A[a], %[b]\n\t"
      "movw %A[r], r0\n\t"
      "mul %B[a], %[b]\n\t"
      "clr %C[r]\n\t"
      "clr %D[r]\n\t"
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "clr r1"
      : [r] "=&r"(r)
      : [a] "r"(a), [b] "r"(b));
  return r;
}

// a * b, a signed, b unsigned (MULSU needs both in r16..r23).
__attribute__((always_inline)) static inline int32_t su(int16_t a, uint16_t b) {
  int32_t r;
  uint8_t z;
  asm("clr %[z]\n\t"
      "mul %A[a], %A[b]\n\t"
      "movw %A[r], r0\n\t"
      "mulsu %B[a], %B[b]\n\t"
      "movw %C[r], r0\n\t"
      "mul %B[b], %A[a]\n\t"
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "mulsu %B[a], %A[b]\n\t"
      "sbc %D[r], %[z]\n\t"  // sign of the (signed) partial product: extend it into the top byte
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "clr r1"
      : [r] "=&r"(r), [z] "=&r"(z)
      : [a] "a"(a), [b] "a"(b));
  return r;
}

}  // namespace mul16
