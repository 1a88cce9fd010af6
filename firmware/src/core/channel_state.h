// The state of one channel as the tick walks it (channel.cpp owns the array; avr/pid_ramp.cpp reads it at fixed
// offsets).
#pragma once
#include <stdint.h>

#include "pid.h"
#include "trajectory.h"
#include "valve_pwm.h"

namespace channel {

// State::flags; RAMPED: PID mode with a rate limit (u.step != 0), kept by the mode's configuration.
enum Flag : uint8_t { BB_FILL = 1, BB_VENT = 2, BB_MASK = 3, CLIPPED = 4, RAMPED = 8 };
// (Whether the controller has run since the mode changed is pid.flags & pid::DERIVATIVE.)

// Everything one channel's tick touches, in one place (one struct: the tick walks it with one pointer). The
// fields the tick reads come first: the AVR reaches 63 bytes past a pointer without extra instructions.
struct State {
  uint32_t sp;          // active setpoint: Q6 counts << 16 (rate-limited / trajectory)
  pid::Loop pid;        // integrator, output (-10000 exhaust fully open .. 10000 supply fully open; DUTY: the
                        // duty), the fixed-point gains (from the settings, by configure())
  uint8_t mode;
  uint8_t flags;
  uint16_t target;      // commanded setpoint (PID, BANGBANG) in Q6 counts
  // Fixed-point constants derived from the settings by configure().
  uint16_t p_max;       // count of p_max
  uint16_t zero;        // count of 0 Pa (the lowest setpoint), cached: the tick needs it every tick
  valve::Driver supply;
  valve::Driver exhaust;
  union {
    uint32_t step;      // PID: rate limit per tick (Q6 counts << 16, 0 = none); BANGBANG: half band (counts)
    trajectory::Play play;
  } u;
  int32_t target_pa;    // the commanded setpoint in Pa, after the clip: what is reported
  uint8_t ch;           // this channel's number (the tick walks the states by pointer)
};

}  // namespace channel
