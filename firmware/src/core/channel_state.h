// The state of one channel: what every mode shares (the setpoint path, the controller, the coils) and, in a union,
// the state of the mode it runs (each mode's own member, used only by its file mode_<name>.cpp).
#pragma once
#include <stdint.h>

#include "pid.h"
#include "trajectory.h"
#include "valve_pwm.h"

namespace channel {

// State::flags. CLIPPED: the last setpoint was clipped to [0, p_max]. OPEN_LOOP, VENTED: the mode's drive flags
// (its descriptor's, copied on entry): with valve pairs the exhaust follows the supply coil (the pair acts as one
// 3/2 valve); every coil off whatever the output.
enum Flag : uint8_t { CLIPPED = 1, OPEN_LOOP = 2, VENTED = 4, DRIVE_FLAGS = OPEN_LOOP | VENTED };

// PID mode: the setpoint's rate limit per control update (Q6 counts << 16, 0 = none).
struct Ramp {
  uint32_t step;
};

// BANGBANG mode: the half band in counts and which valve the band last asked for.
struct Bangbang {
  uint16_t half;
  uint8_t state;  // 0 hold, FILL, EMPTY
};

// Everything one channel's control update and coil drive touch, in one struct.
struct State {
  uint32_t sp;          // active setpoint: Q6 counts << 16 (rate-limited / trajectory)
  pid::Loop pid;        // integrator, output (-10000 exhaust fully open .. 10000 supply fully open; DUTY: the
                        // duty), the fixed-point gains (from the settings, by configure())
  uint8_t mode;
  uint8_t flags;
  uint8_t stamp;        // tick number (low byte) of the last control update
  void (*update)(State& s, uint16_t y, uint8_t ticks);  // the mode's control update (its descriptor's, cached)
  uint16_t target;      // commanded setpoint (PID, BANGBANG) in Q6 counts
  uint16_t p_max;       // count of p_max
  uint16_t zero;        // count of 0 Pa (the lowest setpoint)
  valve::Driver supply;
  valve::Driver exhaust;
  union {
    Ramp ramp;
    Bangbang bb;
    trajectory::Play play;
  } m;                  // the running mode's own state
  int32_t target_pa;    // the commanded setpoint in Pa, after the clip: what is reported
  uint8_t ch;           // this channel's number
  int32_t (*setpoint_q8)(const State& s);  // the mode's reported setpoint (its descriptor's, cached: telemetry)
};

// The state of channel ch.
State& state(uint8_t ch);
// True when every channel has a 2/2 exhaust valve (exhaust_valve setting).
bool exhaust_fitted();
// Sets the commanded setpoint of s from pascals: clipped to [0, p_max] (flagged), then to counts.
void set_target(State& s, float pa);
// Setpoint count sp of s clipped to [zero, p_max]; the clip is flagged (CLIPPED).
uint16_t clip(State& s, uint16_t sp);
// Setpoint sp (Q6 counts << 16) of s in Pa Q8: the commanded pascals once reached, otherwise the count converted.
int32_t sp_q8(const State& s);

}  // namespace channel
