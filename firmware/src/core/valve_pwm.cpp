#include "valve_pwm.h"

#include "config.h"
#include "generated/protocol.h"
#include "settings.h"

namespace valve {

static Timing t;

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
  t.hold_q = (uint16_t)(settings::get(Setting::HOLD_DUTY) * 1024.0f + 0.5f);
  t.scale = (uint16_t)((float)t.period * (65536.0f / DUTY_FULL) + 0.5f);
}

// Current timing.
const Timing& timing() { return t; }

// On-ticks for duty, rounded so that neither the on nor the off pulse is shorter than min_pulse.
uint16_t on_ticks_for(uint16_t duty, uint16_t period, uint16_t min_pulse) {
  if (duty > DUTY_FULL) duty = DUTY_FULL;
  uint16_t on = (uint16_t)(((uint32_t)duty * period + DUTY_FULL / 2) / DUTY_FULL);
  if (on > 0 && on < min_pulse) on = (on * 2 >= min_pulse) ? min_pulse : 0;
  uint16_t off = (uint16_t)(period - on);
  if (off > 0 && off < min_pulse) on = (off * 2 >= min_pulse) ? (uint16_t)(period - min_pulse) : period;
  return on;
}

// On-ticks from the configured timing: duty * period / DUTY_FULL as a multiply and a shift.
uint16_t on_ticks_fast(uint16_t duty) {
  if (duty > DUTY_FULL) duty = DUTY_FULL;
  uint16_t on = (uint16_t)(((uint32_t)duty * t.scale + 0x8000u) >> 16);
  if (on > t.period) on = t.period;
  uint16_t min_pulse = t.min_pulse, period = t.period;
  if (on > 0 && on < min_pulse) on = (on * 2 >= min_pulse) ? min_pulse : 0;
  uint16_t off = (uint16_t)(period - on);
  if (off > 0 && off < min_pulse) on = (off * 2 >= min_pulse) ? (uint16_t)(period - min_pulse) : period;
  return on;
}

// Coil off, period restarted.
void Driver::reset() {
  phase_ = 0;
  on_ticks_ = 0;
  since_ = 0xFFFF;
  hold_acc_ = 0;
  on_ = false;
}

// Advances one tick; returns the coil drive.
bool Driver::step(uint16_t duty) {
  if (phase_ >= t.period) phase_ = 0;
  if (phase_ == 0) on_ticks_ = on_ticks_fast(duty);
  bool want;
  if (duty == 0) {
    want = false;                       // full off and full on act at once, not at the next period
  } else if (duty >= DUTY_FULL) {
    want = true;
  } else {
    want = phase_ < on_ticks_;
  }
  ++phase_;
  if (want != on_ && since_ >= t.min_pulse) {
    on_ = want;
    since_ = 0;
    hold_acc_ = 0;
  }
  if (since_ != 0xFFFF) ++since_;
  if (!on_) return false;
  if (t.hit == 0 || since_ <= t.hit || t.hold_q >= 1024) return true;
  hold_acc_ = (uint16_t)(hold_acc_ + t.hold_q);  // first-order sigma-delta: drive fraction = hold_q / 1024
  if (hold_acc_ >= 1024) {
    hold_acc_ = (uint16_t)(hold_acc_ - 1024);
    return true;
  }
  return false;
}

}  // namespace valve
