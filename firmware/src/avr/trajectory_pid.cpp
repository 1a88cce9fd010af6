// channel::trajectory_pid_c on the AVR: every playing channel's setpoint (trajectory::advance_fast: count down
// and add, or switch to the prepared segment), the clip, then a jump into pid::update_avr; a boundary the fast
// path cannot take jumps to channel::trajectory_pid_slow with the arguments untouched. Checked against
// trajectory_pid_c by firmware/tools/kernel_check (simavr).
#include <stddef.h>

#include "core/trajectory_pid.h"

// Register use (avr-gcc ABI): in r24:25 State* (kept until nothing can take the slow path), r22:23 y, r20:21 dy;
// out to update_avr r24:25 &pid, r22:23 sp, r20:21 y, r18:19 dy. Inside: Z the state (or the state + 11 for
// the second segment), r27:r26:r19:r18 the setpoint (Q16), r0 the play flags.
static_assert(offsetof(channel::State, sp) == 0 && offsetof(channel::State, pid) == 4 &&
                  offsetof(channel::State, flags) == 26 && offsetof(channel::State, p_max) == 29 &&
                  offsetof(channel::State, zero) == 31 && offsetof(channel::State, u) == 43,
              "the kernel reads the state at fixed offsets");
static_assert(offsetof(trajectory::Play, flags) == 0 && offsetof(trajectory::Play, cur) == 1 &&
                  offsetof(trajectory::Play, next_from_c) == 2 && offsetof(trajectory::Play, s) == 4 &&
                  sizeof(trajectory::Seg) == 11 && offsetof(trajectory::Seg, inc) == 0 &&
                  offsetof(trajectory::Seg, left) == 4,
              "the kernel reads the playback at fixed offsets");
static_assert(channel::CLIPPED == 4, "the kernel's clip flag");

namespace channel {

// One TRAJECTORY step of channel state s, as trajectory_pid_c.
__attribute__((naked, noinline, used)) void trajectory_pid_avr(State*, uint16_t, int16_t) {
  asm volatile(
      "movw r30, r24\n\t"
      "ldd r0, Z+43\n\t"  // DONE: the setpoint stays
      "sbrc r0, 0\n\t"
      "rjmp 5f\n\t"
      "ldd r18, Z+44\n\t"  // the current segment
      "tst r18\n\t"
      "breq 1f\n\t"
      "adiw r30, 11\n\t"
      "1: ldd r26, Z+51\n\t"  // left
      "ldd r27, Z+52\n\t"
      "cpi r26, 2\n\t"
      "cpc r27, r1\n\t"
      "brlo 3f\n\t"
      "sbiw r26, 1\n\t"  // inside the segment: count down, add the increment
      "std Z+51, r26\n\t"
      "std Z+52, r27\n\t"
      "ldd r18, Z+47\n\t"
      "ldd r19, Z+48\n\t"
      "ldd r26, Z+49\n\t"
      "ldd r27, Z+50\n\t"
      "movw r30, r24\n\t"
      "ld r0, Z\n\t"
      "add r18, r0\n\t"
      "ldd r0, Z+1\n\t"
      "adc r19, r0\n\t"
      "ldd r0, Z+2\n\t"
      "adc r26, r0\n\t"
      "ldd r0, Z+3\n\t"
      "adc r27, r0\n\t"
      "rjmp 6f\n\t"
      "3: movw r30, r24\n\t"  // the boundary: only when prepared and not held, else the slow path
      "sbiw r26, 1\n\t"
      "brne 10f\n\t"
      "mov r18, r0\n\t"
      "andi r18, 12\n\t"
      "cpi r18, 4\n\t"
      "brne 10f\n\t"
      "mov r18, r0\n\t"  // not READY; DONE when the prepared segment ENDS
      "andi r18, 0xFB\n\t"
      "sbrc r18, 4\n\t"
      "ori r18, 1\n\t"
      "std Z+43, r18\n\t"
      "ldd r18, Z+44\n\t"
      "ldi r19, 1\n\t"
      "eor r18, r19\n\t"
      "std Z+44, r18\n\t"
      "clr r18\n\t"  // from next_from_c
      "clr r19\n\t"
      "ldd r26, Z+45\n\t"
      "ldd r27, Z+46\n\t"
      "rjmp 6f\n\t"
      "5: ld r18, Z\n\t"
      "ldd r19, Z+1\n\t"
      "ldd r26, Z+2\n\t"
      "ldd r27, Z+3\n\t"
      "rjmp 7f\n\t"
      "6: st Z, r18\n\t"
      "std Z+1, r19\n\t"
      "std Z+2, r26\n\t"
      "std Z+3, r27\n\t"
      "7: ldd r24, Z+26\n\t"  // clip the count (r27:r26) to [zero, p_max], flagged
      "andi r24, 0xFB\n\t"
      "ldd r18, Z+29\n\t"
      "ldd r19, Z+30\n\t"
      "cp r18, r26\n\t"
      "cpc r19, r27\n\t"
      "brlo 8f\n\t"
      "ldd r18, Z+31\n\t"
      "ldd r19, Z+32\n\t"
      "cp r26, r18\n\t"
      "cpc r27, r19\n\t"
      "brlo 8f\n\t"
      "movw r18, r26\n\t"
      "rjmp 9f\n\t"
      "8: ori r24, 4\n\t"
      "9: std Z+26, r24\n\t"
      "movw r26, r18\n\t"  // update_avr(&s->pid, sp, y, dy)
      "movw r18, r20\n\t"
      "movw r20, r22\n\t"
      "movw r22, r26\n\t"
      "movw r24, r30\n\t"
      "adiw r24, 4\n\t"
      "jmp sg_pid_update_core\n\t"
      "10: jmp _ZN7channel19trajectory_pid_slowERNS_5StateEji\n\t");
}

}  // namespace channel
