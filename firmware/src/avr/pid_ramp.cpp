// channel::ramp_c followed by pid::update on the AVR: the rate limiter of every rate-limited PID channel, every
// tick, in registers, then a jump into pid::update_avr (no call, no saved registers between the two). Checked
// against ramp_c + update_c by firmware/tools/kernel_check (simavr).
#include <stddef.h>

#include "core/ramp.h"

// Register use (avr-gcc ABI): in r24:25 State*, r22:23 y, r20:21 dy; out to update_avr r24:25 &pid, r22:23 sp,
// r20:21 y, r18:19 dy. Inside: Z the state, r27..r24 the setpoint (Q16), r23:22 the commanded count.
static_assert(offsetof(channel::State, sp) == 0 && offsetof(channel::State, pid) == 4 &&
                  offsetof(channel::State, pid) + offsetof(pid::Loop, flags) == 24 &&
                  offsetof(channel::State, target) == 27 && offsetof(channel::State, p_max) == 29 &&
                  offsetof(channel::State, zero) == 31 && offsetof(channel::State, u) == 43,
              "the kernel reads the state at fixed offsets");

namespace channel {

// One rate-limited PID step of channel state s, as ramp_c then pid::update_c.
__attribute__((naked, noinline, used)) void ramp_pid_avr(State*, uint16_t, int16_t) {
  asm volatile(
      "movw r30, r24\n\t"
      "movw r18, r20\n\t"  // dy, y where update_avr takes them
      "movw r20, r22\n\t"
      "ld r24, Z\n\t"
      "ldd r25, Z+1\n\t"
      "ldd r26, Z+2\n\t"
      "ldd r27, Z+3\n\t"
      "ldd r0, Z+24\n\t"  // first step since the mode changed: from the reading clipped to [zero, p_max]
      "sbrc r0, 0\n\t"
      "rjmp 1f\n\t"
      "ldd r26, Z+31\n\t"
      "ldd r27, Z+32\n\t"
      "cp r20, r26\n\t"
      "cpc r21, r27\n\t"
      "brlo 2f\n\t"
      "ldd r26, Z+29\n\t"
      "ldd r27, Z+30\n\t"
      "cp r26, r20\n\t"
      "cpc r27, r21\n\t"
      "brlo 2f\n\t"
      "movw r26, r20\n\t"
      "2: clr r24\n\t"
      "clr r25\n\t"
      "1: ldd r22, Z+27\n\t"  // t = target << 16
      "ldd r23, Z+28\n\t"
      "cp r24, r1\n\t"
      "cpc r25, r1\n\t"
      "cpc r26, r22\n\t"
      "cpc r27, r23\n\t"
      "breq 9f\n\t"
      "brlo 3f\n\t"
      "ldd r0, Z+43\n\t"  // sp > t: n = sp - step; below t or wrapped -> t
      "sub r24, r0\n\t"
      "ldd r0, Z+44\n\t"
      "sbc r25, r0\n\t"
      "ldd r0, Z+45\n\t"
      "sbc r26, r0\n\t"
      "ldd r0, Z+46\n\t"
      "sbc r27, r0\n\t"
      "brcs 8f\n\t"
      "cp r24, r1\n\t"
      "cpc r25, r1\n\t"
      "cpc r26, r22\n\t"
      "cpc r27, r23\n\t"
      "brsh 9f\n\t"
      "rjmp 8f\n\t"
      "3: ldd r0, Z+43\n\t"  // sp < t: n = sp + step; above t or wrapped -> t
      "add r24, r0\n\t"
      "ldd r0, Z+44\n\t"
      "adc r25, r0\n\t"
      "ldd r0, Z+45\n\t"
      "adc r26, r0\n\t"
      "ldd r0, Z+46\n\t"
      "adc r27, r0\n\t"
      "brcs 8f\n\t"
      "cp r1, r24\n\t"
      "cpc r1, r25\n\t"
      "cpc r22, r26\n\t"
      "cpc r23, r27\n\t"
      "brsh 9f\n\t"
      "8: clr r24\n\t"
      "clr r25\n\t"
      "movw r26, r22\n\t"
      "9: st Z, r24\n\t"
      "std Z+1, r25\n\t"
      "std Z+2, r26\n\t"
      "std Z+3, r27\n\t"
      "movw r22, r26\n\t"  // update_avr(&s->pid, sp >> 16, y, dy)
      "movw r24, r30\n\t"
      "adiw r24, 4\n\t"
      "jmp sg_pid_update_core\n\t");
}

}  // namespace channel
