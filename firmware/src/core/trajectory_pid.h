// One TRAJECTORY-mode step of a channel: the profile's setpoint (trajectory::advance_fast, or the slow path at an
// unprepared boundary), clipped to [zero, p_max], then the PID update. trajectory_pid_c is the reference (the
// native builds run it); the AVR runs trajectory_pid_avr (avr/trajectory_pid.cpp), the fast path hand-written,
// checked by firmware/tools/kernel_check.
#pragma once
#include <stdint.h>

#include "config.h"

#include "channel_state.h"

namespace channel {

// Setpoint count sp of channel state s clipped to [zero, p_max]; the clip is flagged (CLIPPED).
inline uint16_t clip_c(State& s, uint16_t sp) {
  uint16_t zero = s.zero, pmax = s.p_max;
  bool high = sp > pmax, low = sp < zero;
  s.flags = (uint8_t)((s.flags & ~CLIPPED) | (high || low ? CLIPPED : 0));
  return high ? pmax : low ? zero : sp;
}

// The step when advance_fast cannot take the boundary: trajectory::boundary, the clip, the PID (channel.cpp;
// the AVR kernel jumps to it).
void trajectory_pid_slow(State& s, uint16_t y, int16_t dy);

// One step of channel state s from the filtered reading y (dy: its change in the last tick).
inline void trajectory_pid_c(State& s, uint16_t y, int16_t dy) {
  uint32_t sp32 = s.sp;
  if (!trajectory::advance_fast(s.u.play, sp32)) {
    trajectory_pid_slow(s, y, dy);
    return;
  }
  s.sp = sp32;
  pid::update_c(s.pid, clip_c(s, (uint16_t)(sp32 >> 16)), y, dy);
}

#if SG_ASM_KERNELS
// trajectory_pid_c hand-written for the AVR (the slow path jumps to trajectory_pid_slow); it uses r2..r5 without
// saving them, so it is called through trajectory_pid_call only.
void trajectory_pid_avr(State* s, uint16_t y, int16_t dy);

// Calls trajectory_pid_avr with r2..r5 clobbered (the caller saves them once, not every call).
__attribute__((always_inline)) inline void trajectory_pid_call(State* s, uint16_t y, int16_t dy) {
  register State* a asm("r24") = s;
  register uint16_t b asm("r22") = y;
  register int16_t c asm("r20") = dy;
  asm volatile("call _ZN7channel18trajectory_pid_avrEPNS_5StateEji"
               : "+r"(a), "+r"(b), "+r"(c)
               :
               : "r0", "r2", "r3", "r4", "r5", "r18", "r19", "r26", "r27", "r30", "r31", "memory");
}
#endif

}  // namespace channel
