// channel::drive_all_c on the AVR: both coil drivers of every channel in one call (channel::step_c twice per
// channel, the exhaust duty worked out in between; the channel's phase tested once: a body with the period-start
// latch and one without; the phase of the channel before is the stagger earlier, channel::phase_before).
// Checked against drive_all_c by firmware/tools/kernel_check (simavr).
#include <stddef.h>

#include "core/drive.h"

namespace channel {

static_assert(offsetof(State, pid) + offsetof(pid::Loop, out) == 8 && offsetof(State, mode) == 25 &&
                  offsetof(State, supply) == 33 && offsetof(State, exhaust) == 38,
              "the kernel reads the state at fixed offsets");
static_assert(offsetof(valve::Timing, period) == 0 && offsetof(valve::Timing, min_pulse) == 2 &&
                  offsetof(valve::Timing, scale) == 8 && offsetof(valve::Timing, min8) == 10 &&
                  offsetof(valve::Timing, hit8) == 11 && offsetof(valve::Timing, hold8) == 12 &&
                  offsetof(valve::Timing, stagger) == 13,
              "the kernel reads the timing at fixed offsets");
static_assert(sizeof(valve::Driver) == 5, "the kernel reads a coil's state at fixed offsets");
static_assert(proto::Mode::VENT == 0 && proto::Mode::DUTY == 1 && proto::Mode::POT_DUTY == 5, "the kernel's modes");

// Both coils of channels st[0..n-1] for one tick, as drive_all_c.
uint32_t drive_all_avr(State* st, uint8_t n, bool pairs) {
  uint8_t sup, exh, dem, hold, hit;
  State* p = st + (n - 1);
  asm volatile(
      // One tick of the coil at Z+o (step_c: Driver::latch at the period start, then advance_c; on_ticks_ +0,
      // hold_acc_ +2, since_ +3, on_ +4) with duty r21:r20 and the phase in r27:r26 (still the phase after it;
      // latch: the phase is 0 and the on-time is latched); hold8 and hit8 in hold and hit; the coil drive into
      // r24. Uses r18, r19, r22..r25.
      ".macro SG_STEP o, latch\n\t"
      ".if \\latch\n\t"  // the period starts: latch the on-time (then want = on-time > 0: the phase is 0)
      "cp r20, __zero_reg__\n\t"  // duty 0: no on-time
      "cpc r21, __zero_reg__\n\t"
      "brne 20f\n\t"
      "std Z+\\o, __zero_reg__\n\t"
      "std Z+\\o+1, __zero_reg__\n\t"
      "ldi r24, 0\n\t"
      "rjmp 2f\n\t"
      "20: lds r24, %[t]\n\t"  // period
      "lds r25, %[t]+1\n\t"
      "cpi r20, lo8(%[full])\n\t"  // full duty (or more): the whole period
      "ldi r22, hi8(%[full])\n\t"
      "cpc r21, r22\n\t"
      "brlo 21f\n\t"
      "std Z+\\o, r24\n\t"
      "std Z+\\o+1, r25\n\t"
      "ldi r24, 1\n\t"
      "rjmp 2f\n\t"
      "21: lds r18, %[t]+8\n\t"  // duty * scale: bytes 1..3 (byte 0 cannot carry into the rounding); r27 is 0
      "lds r19, %[t]+9\n\t"
      "mul r20, r18\n\t"
      "mov r26, r1\n\t"
      "mul r21, r19\n\t"
      "movw r22, r0\n\t"
      "mul r20, r19\n\t"
      "add r26, r0\n\t"
      "adc r22, r1\n\t"
      "adc r23, r27\n\t"
      "mul r21, r18\n\t"
      "add r26, r0\n\t"
      "adc r22, r1\n\t"
      "adc r23, r27\n\t"
      "clr r1\n\t"
      "lsl r26\n\t"  // + 0x8000: round
      "adc r22, __zero_reg__\n\t"
      "adc r23, __zero_reg__\n\t"
      "cp r24, r22\n\t"  // at most the period
      "cpc r25, r23\n\t"
      "brsh 23f\n\t"
      "movw r22, r24\n\t"
      "23: lds r26, %[t]+2\n\t"  // min_pulse
      "lds r27, %[t]+3\n\t"
      "cp r22, __zero_reg__\n\t"  // 0 < on < min_pulse -> min_pulse when 2 on >= min_pulse, else 0
      "cpc r23, __zero_reg__\n\t"
      "breq 25f\n\t"
      "cp r22, r26\n\t"
      "cpc r23, r27\n\t"
      "brsh 25f\n\t"
      "movw r18, r22\n\t"
      "lsl r18\n\t"
      "rol r19\n\t"
      "movw r22, r26\n\t"
      "cp r18, r26\n\t"
      "cpc r19, r27\n\t"
      "brsh 25f\n\t"
      "clr r22\n\t"
      "clr r23\n\t"
      "25: movw r18, r24\n\t"  // off = period - on; 0 < off < min_pulse -> period - min_pulse or period
      "sub r18, r22\n\t"
      "sbc r19, r23\n\t"
      "breq 27f\n\t"
      "cp r18, r26\n\t"
      "cpc r19, r27\n\t"
      "brsh 27f\n\t"
      "lsl r18\n\t"
      "rol r19\n\t"
      "movw r22, r24\n\t"
      "cp r18, r26\n\t"
      "cpc r19, r27\n\t"
      "brlo 27f\n\t"
      "sub r22, r26\n\t"
      "sbc r23, r27\n\t"
      "27: std Z+\\o, r22\n\t"
      "std Z+\\o+1, r23\n\t"
      "clr r26\n\t"  // the phase (0) again
      "clr r27\n\t"
      "ldi r24, 1\n\t"
      "cp r22, __zero_reg__\n\t"
      "cpc r23, __zero_reg__\n\t"
      "brne 2f\n\t"
      "ldi r24, 0\n\t"  // (on to 2: below)
      ".else\n\t"
      "30: ldi r24, 0\n\t"  // want: 0 for duty 0, 1 for full duty, else phase < on-time
      "cp r20, __zero_reg__\n\t"
      "cpc r21, __zero_reg__\n\t"
      "breq 2f\n\t"
      "ldi r24, 1\n\t"
      "cpi r20, lo8(%[full])\n\t"
      "ldi r25, hi8(%[full])\n\t"
      "cpc r21, r25\n\t"
      "brsh 2f\n\t"
      "ldd r18, Z+\\o\n\t"
      "ldd r19, Z+\\o+1\n\t"
      "cp r26, r18\n\t"
      "cpc r27, r19\n\t"
      "brlo 2f\n\t"
      "ldi r24, 0\n\t"
      ".endif\n\t"
      "2: ldd r25, Z+\\o+3\n\t"  // since
      "ldd r18, Z+\\o+4\n\t"     // on
      "cp r24, r18\n\t"
      "breq 3f\n\t"
      "lds r19, %[t]+10\n\t"  // a change only after min_pulse ticks (min8)
      "cp r25, r19\n\t"
      "brlo 3f\n\t"
      "std Z+\\o+4, r24\n\t"
      "mov r18, r24\n\t"
      "clr r25\n\t"
      "std Z+\\o+2, __zero_reg__\n\t"
      "3: cpi r25, 0x7F\n\t"
      "breq 4f\n\t"
      "inc r25\n\t"
      "4: std Z+\\o+3, r25\n\t"
      "ldi r24, 0\n\t"
      "tst r18\n\t"
      "breq 6f\n\t"
      "ldi r24, 1\n\t"
      "tst %[hold]\n\t"  // hold duty chopped? (hold8)
      "breq 6f\n\t"
      "cp %[hit], r25\n\t"  // still inside the hit time (hit8)
      "brsh 6f\n\t"
      "ldd r18, Z+\\o+2\n\t"  // sigma-delta: drive on the accumulator's carry
      "add r18, %[hold]\n\t"
      "std Z+\\o+2, r18\n\t"
      "brcs 6f\n\t"
      "ldi r24, 0\n\t"
      "6:\n\t"
      ".endm\n\t"
      ".macro SG_BODY latch\n\t"  // the channel, with or without the latch
      "clr r20\n\t"  // supply duty: out > 0 (0 in VENT)
      "clr r21\n\t"
      "ldd r24, Z+25\n\t"
      "tst r24\n\t"
      "breq 1f\n\t"
      "ldd r20, Z+8\n\t"
      "ldd r21, Z+9\n\t"
      "sbrs r21, 7\n\t"
      "rjmp 1f\n\t"
      "clr r20\n\t"
      "clr r21\n\t"
      "1: SG_STEP 33, \\latch\n\t"
      "lsr r24\n\t"  // supply coil into bit 0 of sup (shifted up once per channel)
      "rol %[sup]\n\t"
      "brts 2f\n\t"  // (branches reach 64 words: the coil's steps are longer)
      "lsl %[exh]\n\t"
      "rjmp 7f\n\t"
      "2: clr r20\n\t"  // exhaust duty: open loop as the supply coil, else full - the exhaust output, VENT 0
      "clr r21\n\t"
      "ldd r25, Z+25\n\t"
      "cpi r25, 1\n\t"
      "breq 3f\n\t"
      "cpi r25, 5\n\t"
      "breq 3f\n\t"
      "tst r25\n\t"
      "breq 4f\n\t"
      "ldi r20, lo8(%[full])\n\t"
      "ldi r21, hi8(%[full])\n\t"
      "ldd r18, Z+8\n\t"
      "ldd r19, Z+9\n\t"
      "sbrs r19, 7\n\t"
      "rjmp 4f\n\t"
      "add r20, r18\n\t"
      "adc r21, r19\n\t"
      "rjmp 4f\n\t"
      "3: ldd r18, Z+37\n\t"
      "tst r18\n\t"
      "breq 4f\n\t"
      "ldi r20, lo8(%[full])\n\t"
      "ldi r21, hi8(%[full])\n\t"
      "4: SG_STEP 38, \\latch\n\t"
      "lsr r24\n\t"  // exhaust coil into bit 0 of exh
      "rol %[exh]\n\t"
      "7: ldd r18, Z+37\n\t"  // wants air: supply coil open or out > 0 (not in VENT)
      "tst r18\n\t"
      "brne 8f\n\t"
      "ldd r25, Z+25\n\t"
      "tst r25\n\t"
      "breq 9f\n\t"
      "ldd r18, Z+8\n\t"
      "ldd r19, Z+9\n\t"
      "cp r1, r18\n\t"
      "cpc r1, r19\n\t"
      "brge 9f\n\t"
      "8: inc %[dem]\n\t"
      "9:\n\t"
      ".endm\n\t"
      "bst %[pairs], 0\n\t"
      "lds r26, %[phase]\n\t"  // the last channel's phase
      "lds r27, %[phase]+1\n\t"
      "lds %[hold], %[t]+12\n\t"  // the hit-and-hold constants, once for every coil
      "lds %[hit], %[t]+11\n\t"
      "clr %[sup]\n\t"
      "clr %[exh]\n\t"
      "clr %[dem]\n\t"
      "70: sbiw r26, 0\n\t"  // every channel, the last first; its phase decides which body runs
      "brne 71f\n\t"
      "rjmp 72f\n\t"  // (branches reach 64 words: the bodies are longer)
      "71: SG_BODY 0\n\t"
      "rjmp 73f\n\t"
      "72: SG_BODY 1\n\t"
      "73: subi r30, lo8(%[size])\n\t"
      "sbci r31, hi8(%[size])\n\t"
      "dec %[n]\n\t"
      "breq 75f\n\t"
      "lds r24, %[t]+13\n\t"  // the channel before: stagger ticks behind (phase_before)
      "lds r25, %[t]+14\n\t"
      "sub r26, r24\n\t"
      "sbc r27, r25\n\t"
      "brcc 74f\n\t"
      "lds r24, %[t]\n\t"  // wrapped: + period
      "lds r25, %[t]+1\n\t"
      "add r26, r24\n\t"
      "adc r27, r25\n\t"
      "74: rjmp 70b\n\t"
      "75:\n\t"
      ".purgem SG_BODY\n\t"
      ".purgem SG_STEP\n\t"
      : [sup] "=&r"(sup), [exh] "=&r"(exh), [dem] "=&r"(dem), [hold] "=&r"(hold), [hit] "=&r"(hit), [n] "+r"(n),
        "+z"(p)
      : [pairs] "r"(pairs), [phase] "i"(&valve::detail::phase), [t] "i"(&valve::detail::t),
        [full] "n"(valve::DUTY_FULL), [size] "n"(sizeof(State))
      : "r18", "r19", "r20", "r21", "r22", "r23", "r24", "r25", "r26", "r27", "memory");
  return sup | (uint32_t)exh << 8 | (dem ? 1UL << 16 : 0);
}

}  // namespace channel
