// PID pressure controller: P on error, I with clamping anti-windup, D on measurement, setpoint feed-forward.
#pragma once

namespace pid {

struct Gains {
  float kp, ki, kd, kff;  // duty per Pa, duty per (Pa s), duty s per Pa, duty per Pa of setpoint
  float out_min, out_max; // output limits (duty fraction; -1 allowed with an exhaust valve)
};

struct State {
  float integral;         // duty fraction
  bool started;           // false until the first step (no derivative kick)
};

// Clears the integrator and derivative history.
void reset(State& s);
// One update over dt seconds (previous = the measurement of the last step); returns the output within
// [out_min, out_max].
float step(State& s, const Gains& g, float setpoint, float measurement, float previous, float dt);

}  // namespace pid
