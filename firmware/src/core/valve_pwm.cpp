#include "valve_pwm.h"

#include "config.h"
#include "generated/protocol.h"
#include "settings.h"

namespace valve {

namespace detail {
Timing t;
uint16_t phase;
}  // namespace detail
using detail::t;
using detail::phase;

// Recomputes the timing from the settings.
void configure() {
  using namespace proto;
  float hz = settings::get(Setting::PWM_HZ);
  uint32_t period = (uint32_t)((float)cfg::TICK_HZ / hz + 0.5f);
  if (period < 2) period = 2;
  t.period = (uint16_t)period;
  t.min_pulse = (uint16_t)(settings::get(Setting::MIN_PULSE) * cfg::TICK_HZ + 0.5f);
  if (t.min_pulse > t.period / 2) t.min_pulse = (uint16_t)(t.period / 2);
  t.hit = (uint16_t)(settings::get(Setting::HIT_TIME) * cfg::TICK_HZ + 0.5f);
  t.hold_q = (uint16_t)(settings::get(Setting::HOLD_DUTY) * 256.0f + 0.5f);
  t.scale = (uint16_t)((float)t.period * (65536.0f / DUTY_FULL) + 0.5f);
  derive(t);
}

// Current timing.
const Timing& timing() { return t; }

// Restarts the shared PWM phase.
void reset_phase() { phase = 0; }
// On-ticks for duty, rounded so that neither the on nor the off pulse is shorter than min_pulse.
uint16_t on_ticks_for(uint16_t duty, uint16_t period, uint16_t min_pulse) {
  if (duty > DUTY_FULL) duty = DUTY_FULL;
  uint16_t on = (uint16_t)(((uint32_t)duty * period + DUTY_FULL / 2) / DUTY_FULL);
  if (on > 0 && on < min_pulse) on = (on * 2 >= min_pulse) ? min_pulse : 0;
  uint16_t off = (uint16_t)(period - on);
  if (off > 0 && off < min_pulse) on = (off * 2 >= min_pulse) ? (uint16_t)(period - min_pulse) : period;
  return on;
}

// Latches the on-time of the period starting now (on_ticks_fast gives 0 for duty 0 and the whole period from full
// duty on).
void Driver::latch(uint16_t duty) { on_ticks_ = on_ticks_fast(duty); }

// Coil off.
void Driver::reset() {
  on_ticks_ = 0;
  since_ = 0x7F;
  hold_acc_ = 0;
  on_ = false;
}

}  // namespace valve
