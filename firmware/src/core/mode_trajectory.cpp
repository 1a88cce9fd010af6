// TRAJECTORY: the on-board piecewise-linear profile (trajectory.h) as the setpoint, clipped to [0, p_max], tracked
// by the PID. The profile advances tick by tick (timing exact to the millisecond) and is sampled at each update.
#include "channel.h"
#include "generated/protocol.h"
#include "modes.h"
#include "sensors.h"
#include "settings.h"
#include "systick.h"

namespace channel {

// Starts channel ch's loaded trajectory from the measured pressure (loops, 0 = forever); its first setpoint is
// 1 ms into the profile.
void start_trajectory(uint8_t ch, uint16_t loops) {
  set_mode(ch, proto::Mode::TRAJECTORY);
  State& s = state(ch);
  trajectory::start(s.m.play, ch, sensors::count(ch), loops, s.sp);
  s.stamp = (uint8_t)systick::ticks();  // the next update advances the profile by the ticks since now
}

// True while channel ch plays a trajectory that has not finished.
bool playing(uint8_t ch) {
  const State& s = state(ch);
  return s.mode == proto::Mode::TRAJECTORY && !trajectory::finished(s.m.play);
}

// Main loop: prepares every playing trajectory's next segment (so the update only swaps it in at the boundary).
void prepare() {
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    State& s = state(c);
    if (s.mode == proto::Mode::TRAJECTORY) trajectory::prepare(s.m.play, c);
  }
}

// True when channel ch's trajectory has its next segment prepared (tests).
bool next_segment_ready(uint8_t ch) {
  const State& s = state(ch);
  return s.mode == proto::Mode::TRAJECTORY && trajectory::prepared(s.m.play);
}

// One update: the profile advanced by the ticks since the last one, the clip, the PID.
static void trajectory_update(State& s, uint16_t y, uint8_t ticks) {
  for (; ticks; --ticks) trajectory::advance(s.m.play, s.ch, s.sp);
  pid::update(s.pid, clip(s, (uint16_t)(s.sp >> 16)), y);
}

// The profile's setpoint (p_max or 0 while clipped, the last point once finished).
static int32_t trajectory_setpoint(const State& s) {
  if (s.flags & CLIPPED) {
    return (uint16_t)(s.sp >> 16) > s.p_max ? (int32_t)(settings::get(proto::Setting::P_MAX, s.ch) * 256.0f) : 0;
  }
  if (trajectory::finished(s.m.play)) return trajectory::last_pa(s.ch) * 256;
  return sp_q8(s);
}

// SET_MODE TRAJECTORY needs a loaded profile (at least one point and a duration > 0).
static uint8_t trajectory_selectable(uint8_t ch) {
  return trajectory::startable(ch) ? proto::Status::OK : proto::Status::TRAJECTORY_INVALID;
}

// SET_MODE TRAJECTORY plays the loaded profile once.
static void trajectory_select(uint8_t ch) { start_trajectory(ch, 1); }

// trajectory: enter, configure, update, setpoint_q8, selectable, select, flags (modes.h).
extern const ModeOps TRAJECTORY_MODE SG_FLASH = {
    no_op, no_op, trajectory_update, trajectory_setpoint, trajectory_selectable, trajectory_select, 0};

}  // namespace channel
