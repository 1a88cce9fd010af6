#include "pid.h"

namespace pid {

// Clears the integrator and derivative history.
void reset(State& s) {
  s.integral = 0.0f;
  s.started = false;
}

// One PID update; the integrator only moves when that does not push a saturated output further.
float step(State& s, const Gains& g, float setpoint, float measurement, float previous, float dt) {
  float error = setpoint - measurement;
  float d = 0.0f;
  if (s.started && g.kd != 0.0f) d = -g.kd * (measurement - previous) / dt;
  s.started = true;
  float base = g.kp * error + d + g.kff * setpoint;
  float trial = s.integral + g.ki * error * dt;
  float out = base + trial;
  bool push_high = out > g.out_max && error > 0.0f;
  bool push_low = out < g.out_min && error < 0.0f;
  if (!push_high && !push_low) s.integral = trial;
  // Keep the integrator itself inside the output range so it recovers at once when the error changes sign.
  if (s.integral > g.out_max) s.integral = g.out_max;
  if (s.integral < g.out_min) s.integral = g.out_min;
  out = base + s.integral;
  if (out > g.out_max) out = g.out_max;
  if (out < g.out_min) out = g.out_min;
  return out;
}

}  // namespace pid
