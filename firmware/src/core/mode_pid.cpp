// PID: the PID on the filtered pressure towards the commanded setpoint, optionally rate-limited (`rate_limit`:
// the setpoint moves one step per control update, starting from the measured pressure after a mode change).
#include "channel.h"
#include "generated/protocol.h"
#include "modes.h"
#include "sensors.h"
#include "settings.h"

namespace channel {

// PID to pressure pa (clipped to [0, p_max]; the clip is flagged).
void set_pressure(uint8_t ch, float pa) {
  set_mode(ch, proto::Mode::PID);
  set_target(state(ch), pa);
}

// The rate limit per control update in Q6 counts << 16 from the channel's `rate_limit` setting (0 = none).
static void pid_configure(State& s) {
  float rate = settings::get(proto::Setting::RATE_LIMIT, s.ch);
  float q = rate / sensors::pa_per_count(s.ch) * (65536.0f / cfg::CONTROL_HZ);
  s.m.ramp.step = !(rate > 0.0f) ? 0 : q >= 4.0e9f ? 0xFFFFFFFFUL : q < 1.0f ? 1 : (uint32_t)(q + 0.5f);
}

// The rate-limited setpoint of s from the filtered reading y: one step towards the commanded count, from the
// measured pressure (within [0, p_max]) on the first update since the mode changed.
static uint16_t ramp(State& s, uint16_t y) {
  const uint32_t step = s.m.ramp.step;
  uint32_t t = (uint32_t)s.target << 16;
  if (step == 0) return (uint16_t)((s.sp = t) >> 16);
  uint32_t sp = s.sp;
  if (!(s.pid.flags & pid::DERIVATIVE)) {
    uint16_t from = y < s.zero ? s.zero : y > s.p_max ? s.p_max : y;
    sp = (uint32_t)from << 16;
  }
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

// One update: the (rate-limited) setpoint, then the PID.
static void pid_update(State& s, uint16_t y, uint8_t) { pid::update(s.pid, ramp(s, y), y); }

// The setpoint: the commanded one once reached, the ramp's on the way.
static int32_t pid_setpoint(const State& s) {
  return s.sp == (uint32_t)s.target << 16 ? s.target_pa * 256 : sp_q8(s);
}

// pid: enter, configure, update, setpoint_q8, selectable, select, flags (modes.h).
extern const ModeOps PID_MODE SG_FLASH = {
    no_op, pid_configure, pid_update, pid_setpoint, nullptr, nullptr, 0};

}  // namespace channel
