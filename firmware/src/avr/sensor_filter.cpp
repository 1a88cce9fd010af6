// sensors::filter on the AVR: the same arithmetic as sensors::filter_c (core/sensor_filter.h, the reference the
// native tests run), hand-written because it runs for every sensor every tick (about 55 cycles a sensor instead
// of about 90; alpha 0 and the first tick are tested once, not per sensor). Checked against filter_c on random inputs by firmware/tools/kernel_check (simavr).
#include <stddef.h>

#include "core/sensor_filter.h"

static_assert(sizeof(sensors::detail::Hot) == 6 && offsetof(sensors::detail::Hot, dy) == 3 &&
                  offsetof(sensors::detail::Hot, rail) == 5,
              "the kernel reads a sensor's state at fixed offsets: y (24 bits) +0, dy +3, rail +5");

namespace sensors {

// Per sensor: r21:r20 the reading, r23:r22 its Q6 count x (then x - old or the change), r25:r24 the old count
// (then the new one), r18 the filter's low byte (then the rail counter), r19 zero or scratch.
void filter_avr(detail::Hot* h, const uint16_t* raw, uint8_t n, uint8_t a, bool prime, uint16_t low, uint16_t high) {
  asm volatile(
      // One pass over the sensors; fast: alpha is not 0 and this is not the first tick (no test per sensor).
      ".macro SG_FILTER fast\n\t"
      "1: ld r20, X+\n\t"
      "ld r21, X+\n\t"
      "cpi r21, 4\n\t"  // above 1023 -> 1023
      "brlo 2f\n\t"
      "ldi r20, 0xFF\n\t"
      "ldi r21, 0x03\n\t"
      "2: ldi r19, 64\n\t"  // x = raw << 6 = raw * 64 (raw < 1024: fits 16 bits)
      "mul r20, r19\n\t"
      "movw r22, r0\n\t"
      "mul r21, r19\n\t"
      "add r23, r0\n\t"
      "clr r1\n\t"
      "ldd r24, Z+1\n\t"  // old = y >> 8
      "ldd r25, Z+2\n\t"
      ".if !\\fast\n\t"
      "tst %[a]\n\t"
      "brne 3f\n\t"
      "st Z, r1\n\t"  // alpha 0: y = x << 8
      "std Z+1, r22\n\t"
      "std Z+2, r23\n\t"
      "sub r22, r24\n\t"
      "sbc r23, r25\n\t"
      "rjmp 6f\n\t"
      ".endif\n\t"
      "3: ld r18, Z\n\t"
      "clr r19\n\t"
      "sub r22, r24\n\t"  // x - old
      "sbc r23, r25\n\t"
      "brcs 4f\n\t"
      "mul r22, %[a]\n\t"  // x >= old: y += (x - old) * alpha
      "add r18, r0\n\t"
      "adc r24, r1\n\t"
      "adc r25, r19\n\t"
      "mul r23, %[a]\n\t"
      "add r24, r0\n\t"
      "adc r25, r1\n\t"
      "rjmp 5f\n\t"
      "4: com r23\n\t"  // x < old: y -= (old - x) * alpha
      "neg r22\n\t"
      "sbci r23, 0xFF\n\t"
      "mul r22, %[a]\n\t"
      "sub r18, r0\n\t"
      "sbc r24, r1\n\t"
      "sbc r25, r19\n\t"
      "mul r23, %[a]\n\t"
      "sub r24, r0\n\t"
      "sbc r25, r1\n\t"
      "5: clr r1\n\t"
      "ldd r22, Z+1\n\t"  // change = new - old
      "ldd r23, Z+2\n\t"
      "st Z, r18\n\t"
      "std Z+1, r24\n\t"
      "std Z+2, r25\n\t"
      "sub r24, r22\n\t"
      "sbc r25, r23\n\t"
      "movw r22, r24\n\t"
      ".if !\\fast\n\t"
      "6: tst %[prime]\n\t"  // the first tick reports no change
      "breq 7f\n\t"
      "clr r22\n\t"
      "clr r23\n\t"
      ".endif\n\t"
      "7: std Z+3, r22\n\t"
      "std Z+4, r23\n\t"
      "ldd r18, Z+5\n\t"  // rail counter
      "cp r20, %A[low]\n\t"
      "cpc r21, %B[low]\n\t"
      "brsh 9f\n\t"
      "sbrc r18, 7\n\t"  // below low: count up (restart at 1 coming from the high rail), saturating at 127
      "rjmp 8f\n\t"
      "cpi r18, 127\n\t"
      "brsh 12f\n\t"
      "inc r18\n\t"
      "rjmp 12f\n\t"
      "8: ldi r18, 1\n\t"
      "rjmp 12f\n\t"
      "9: cp %A[high], r20\n\t"
      "cpc %B[high], r21\n\t"
      "brsh 11f\n\t"
      "sbrs r18, 7\n\t"  // above high: count up with bit 7 set (restart at 0x81 coming from the low rail)
      "rjmp 10f\n\t"
      "cpi r18, 255\n\t"
      "breq 12f\n\t"
      "inc r18\n\t"
      "rjmp 12f\n\t"
      "10: ldi r18, 0x81\n\t"
      "rjmp 12f\n\t"
      "11: clr r18\n\t"
      "12: std Z+5, r18\n\t"
      "adiw r30, 6\n\t"
      "dec %[n]\n\t"
      "breq 13f\n\t"
      "rjmp 1b\n\t"
      "13:\n\t"
      ".endm\n\t"
      "tst %[a]\n\t"
      "breq 30f\n\t"
      "tst %[prime]\n\t"
      "brne 30f\n\t"
      "rjmp 31f\n\t"  // (branches reach 64 words: the pass is longer)
      "30: SG_FILTER 0\n\t"
      "rjmp 32f\n\t"
      "31: SG_FILTER 1\n\t"
      "32:\n\t"
      ".purgem SG_FILTER\n\t"
      : [h] "+z"(h), [raw] "+x"(raw), [n] "+r"(n)
      : [a] "r"(a), [prime] "r"(prime), [low] "r"(low), [high] "r"(high)
      : "r0", "r18", "r19", "r20", "r21", "r22", "r23", "r24", "r25", "memory");
}

}  // namespace sensors
