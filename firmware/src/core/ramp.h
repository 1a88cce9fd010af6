// The PID setpoint's rate limiter (PID mode with a rate limit): the setpoint moves one step of s.u.step per tick
// towards the commanded count, starting from the measured pressure on the first step after a mode change.
// ramp_c is the reference (the native builds run it); the AVR runs ramp_pid_avr (avr/pid_ramp.cpp), the same
// arithmetic hand-written and followed by the PID update, checked by firmware/tools/kernel_check.
#pragma once
#include <stdint.h>

#include "config.h"

#include "channel_state.h"

namespace channel {

// The rate-limited setpoint of channel state s this tick from the filtered reading y (count).
inline uint16_t ramp_c(State& s, uint16_t y) {
  uint32_t step = s.u.step;
  uint16_t target = s.target;
  uint32_t sp = s.sp;
  if (!(s.pid.flags & pid::DERIVATIVE)) {  // first step since the mode changed: ramp from the finger
    uint16_t zero = s.zero;
    uint16_t from = y < zero ? zero : y > s.p_max ? s.p_max : y;
    sp = (uint32_t)from << 16;
  }
  uint32_t t = (uint32_t)target << 16;
  if (sp < t) {  // one step towards t, stopping at t (also when the sum wraps)
    uint32_t n = sp + step;
    sp = n < sp || n > t ? t : n;
  } else if (sp > t) {
    uint32_t n = sp - step;
    sp = n > sp || n < t ? t : n;
  }
  s.sp = sp;
  return (uint16_t)(sp >> 16);
}

#if SG_ASM_KERNELS
// ramp_c, then pid::update of s.pid towards the result from y (dy: its change), hand-written for the AVR; it
// uses r2..r5 without saving them, so it is called through ramp_pid_call only.
void ramp_pid_avr(State* s, uint16_t y, int16_t dy);

// Calls ramp_pid_avr with r2..r5 clobbered (the caller saves them once, not every call).
__attribute__((always_inline)) inline void ramp_pid_call(State* s, uint16_t y, int16_t dy) {
  register State* a asm("r24") = s;
  register uint16_t b asm("r22") = y;
  register int16_t c asm("r20") = dy;
  asm volatile("call _ZN7channel12ramp_pid_avrEPNS_5StateEji"
               : "+r"(a), "+r"(b), "+r"(c)
               :
               : "r0", "r2", "r3", "r4", "r5", "r18", "r19", "r26", "r27", "r30", "r31", "memory");
}
#endif

}  // namespace channel
