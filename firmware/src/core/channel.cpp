#include "channel.h"

#include <string.h>

#include "channel_state.h"
#include "drive.h"
#include "generated/protocol.h"
#include "pid.h"
#include "platform.h"
#include "ramp.h"
#include "sensors.h"
#include "settings.h"
#include "trajectory.h"
#include "trajectory_pid.h"
#include "valve_pwm.h"

namespace channel {

using namespace proto;
using valve::DUTY_FULL;

static State st[cfg::CHANNELS];
static bool exhaust_fitted;
static uint8_t supply_out, exhaust_out;  // coil states last written to the platform, bit per channel

// All channels in VENT, controllers and drivers reset.
void reset_all() {
  supply_out = exhaust_out = 0;  // app::init() has just switched every coil off
  valve::reset_phase();
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    State& s = st[c];
    s.sp = 0;
    s.pid.integral = 0;
    s.target_pa = 0;
    s.target = sensors::zero_count(c);
    s.u.step = 0;
    s.supply.reset();
    s.exhaust.reset();
    s.pid.out = 0;
    s.mode = Mode::VENT;
    s.flags = 0;
    s.pid.flags = exhaust_fitted ? pid::BIDIRECTIONAL : 0;
    s.ch = c;
  }
}

// Mode-dependent constant of channel ch from its settings: the PID rate limit (and RAMPED) or the bang-bang half
// band.
static void configure_step(uint8_t ch) {
  State& s = st[ch];
  float cpp = 1.0f / sensors::pa_per_count(ch);  // counts per Pa
  bool ramped = false;
  if (s.mode == Mode::PID) {
    float rate = settings::get(Setting::RATE_LIMIT, ch);
    float q = rate * cpp * (65536.0f / cfg::TICK_HZ);
    s.u.step = !(rate > 0.0f) ? 0 : q >= 4.0e9f ? 0xFFFFFFFFUL : q < 1.0f ? 1 : (uint32_t)(q + 0.5f);
    ramped = s.u.step != 0;
  } else if (s.mode == Mode::BANGBANG) {
    float half = 0.5f * settings::get(Setting::BAND, ch) * cpp;
    s.u.step = half >= 65535.0f ? 65535 : (uint32_t)(half + 0.5f);
  }
  s.flags = (uint8_t)((s.flags & ~RAMPED) | (ramped ? RAMPED : 0));
}

// Sets the commanded setpoint of channel ch from pascals: clipped to [0, p_max] (flagged), then to counts.
static void set_target(uint8_t ch, float pa) {
  State& s = st[ch];
  float pmax = settings::get(Setting::P_MAX, ch);
  bool high = pa > pmax, low = pa < 0.0f;
  float v = high ? pmax : low ? 0.0f : pa;
  s.flags = (uint8_t)((s.flags & ~CLIPPED) | (high || low ? CLIPPED : 0));
  s.target_pa = (int32_t)(v + 0.5f);
  s.target = sensors::count_for_pa(ch, (float)s.target_pa);
}

// Recomputes the fixed-point constants; a lowered p_max clips the running setpoints at once.
void configure() {
  exhaust_fitted = settings::get(Setting::EXHAUST_VALVE) >= 0.5f;
  float dt = 1.0f / cfg::TICK_HZ;
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    State& d = st[c];
    d.pid.gains = pid::make(settings::get(Setting::KP, c), settings::get(Setting::KI, c), settings::get(Setting::KD, c),
                        settings::get(Setting::KFF, c), sensors::pa_per_count(c), dt);
    d.p_max = sensors::count_for_pa(c, settings::get(Setting::P_MAX, c));
    d.zero = d.pid.zero = sensors::zero_count(c);
    d.pid.flags = (uint8_t)((d.pid.flags & pid::DERIVATIVE) | (exhaust_fitted ? pid::BIDIRECTIONAL : 0));
    State& s = d;
    if (s.target_pa > settings::get(Setting::P_MAX, c)) {
      set_target(c, (float)s.target_pa);
    } else {
      s.target = sensors::count_for_pa(c, (float)s.target_pa);  // the calibration may have changed
    }
    configure_step(c);
  }
}

// Current mode of channel ch.
uint8_t mode(uint8_t ch) { return st[ch].mode; }

// Switches mode.
void set_mode(uint8_t ch, uint8_t m) {
  State& s = st[ch];
  if (m != s.mode) {
    s.pid.integral = 0;
    s.flags &= (uint8_t)~BB_MASK;
    s.pid.flags &= (uint8_t)~pid::DERIVATIVE;  // also restarts the rate limiter from the measured pressure
  }
  s.mode = m;
  if (m == Mode::VENT) s.pid.out = 0;
  configure_step(ch);
}

// PID to pressure pa.
void set_pressure(uint8_t ch, float pa) {
  set_mode(ch, Mode::PID);
  set_target(ch, pa);
}

// Open-loop duty.
void set_duty(uint8_t ch, uint16_t d) {
  set_mode(ch, Mode::DUTY);
  st[ch].pid.out = (int16_t)d;
}

// Bang-bang around a setpoint; the band becomes the channel's `band` setting (RAM; SAVE_SETTINGS persists it).
void set_bangbang(uint8_t ch, float pa, float band) {
  settings::set(Setting::BAND, ch, band);
  set_mode(ch, Mode::BANGBANG);
  set_target(ch, pa);
  configure_step(ch);
}

// Starts channel ch's loaded trajectory from the measured pressure.
void start_trajectory(uint8_t ch, uint16_t loops) {
  set_mode(ch, Mode::TRAJECTORY);
  State& s = st[ch];
  trajectory::start(s.u.play, ch, sensors::count(ch), loops, s.sp);
}

// True while channel ch plays a trajectory that has not finished.
bool playing(uint8_t ch) { return st[ch].mode == Mode::TRAJECTORY && !trajectory::finished(st[ch].u.play); }

// Main loop: prepares every playing trajectory's next segment.
void prepare() {
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    if (st[c].mode == Mode::TRAJECTORY) trajectory::prepare(st[c].u.play, c);
  }
}

// True when channel ch's trajectory has its next segment prepared.
bool next_segment_ready(uint8_t ch) { return st[ch].mode == Mode::TRAJECTORY && trajectory::prepared(st[ch].u.play); }

// Forces VENT.
void force_vent(uint8_t ch) { set_mode(ch, Mode::VENT); }

// PID update of channel state s towards count sp from the filtered reading h.
__attribute__((always_inline)) static inline void run_pid(State& s, uint16_t sp, const sensors::detail::Hot& h) {
  pid::update(s.pid, sp, (uint16_t)(h.y >> 8), h.dy);
}

#if SG_ASM_KERNELS
// The count of filtered reading h (h.y >> 8) as two byte loads (the AVR is little-endian; y is h's first field).
__attribute__((always_inline)) static inline uint16_t count_of(const sensors::detail::Hot& h) {
  uint16_t y;
  memcpy(&y, (const uint8_t*)&h + 1, 2);
  return y;
}
#endif

// One rate-limited PID step of channel state s (filtered reading h): ramp_c then the PID update (the AVR runs
// both in one kernel call).
#if SG_ASM_KERNELS
__attribute__((always_inline)) static inline void ramp_pid(State& s, const sensors::detail::Hot& h) {
  ramp_pid_call(&s, count_of(h), h.dy);
}
#else
static void ramp_pid(State& s, const sensors::detail::Hot& h) { run_pid(s, ramp_c(s, (uint16_t)(h.y >> 8)), h); }
#endif

// PID setpoint of channel state s this tick without a rate limit: the commanded count.
__attribute__((noinline)) static uint16_t pid_setpoint(State& s) {
  uint16_t target = s.target;
  s.sp = (uint32_t)target << 16;
  return target;
}

// TRAJECTORY step at a boundary advance_fast cannot take: the slow path, then the clip and the PID update.
__attribute__((used)) void trajectory_pid_slow(State& s, uint16_t y, int16_t dy) {
  trajectory::boundary(s.u.play, s.ch, s.sp);
  pid::update(s.pid, clip_c(s, (uint16_t)(s.sp >> 16)), y, dy);
}

// One TRAJECTORY step of channel state s (filtered reading h): setpoint, clip, PID (on the AVR one kernel call).
#if SG_ASM_KERNELS
__attribute__((always_inline)) static inline void trajectory_pid(State& s, const sensors::detail::Hot& h) {
  trajectory_pid_call(&s, count_of(h), h.dy);
}
#else
static void trajectory_pid(State& s, const sensors::detail::Hot& h) {
  trajectory_pid_c(s, (uint16_t)(h.y >> 8), h.dy);
}
#endif

// BANGBANG mode: fill below the band, stop (or vent) above it.
__attribute__((noinline)) static void bangbang_mode(State& s, const sensors::detail::Hot& h) {
  uint16_t y = (uint16_t)(h.y >> 8);
  uint16_t sp = s.target, half = (uint16_t)s.u.step;
  uint8_t b = s.flags & BB_MASK;
  if ((int32_t)y < (int32_t)sp - half) {
    b = BB_FILL;
  } else if ((int32_t)y > (int32_t)sp + half) {
    b = exhaust_fitted ? BB_VENT : 0;
  } else if (exhaust_fitted && ((b == BB_FILL && y >= sp) || (b == BB_VENT && y <= sp))) {
    b = 0;  // with a sealed exhaust, stop at the setpoint and hold inside the band
  }
  s.flags = (uint8_t)((s.flags & ~BB_MASK) | b);
  s.pid.out = b == BB_FILL ? (int16_t)DUTY_FULL : b == BB_VENT ? -(int16_t)DUTY_FULL : 0;
}

// The control law of channel state s for one tick (filtered reading h): a rate-limited PID and a trajectory run
// setpoint and PID update in one call; the unlimited PID finds its setpoint in a call, then updates from here.
__attribute__((always_inline)) static inline void control(State& s, const sensors::detail::Hot& h) {
  uint16_t sp;
  switch (s.mode) {
    case Mode::PID:
      if (s.flags & RAMPED) {  // u.step != 0
        ramp_pid(s, h);
        return;
      }
      sp = pid_setpoint(s);
      break;
    case Mode::TRAJECTORY:
      trajectory_pid(s, h);
      return;
    case Mode::DUTY:
      return;  // out holds the commanded duty
    case Mode::POT_DUTY:
      s.pid.out = (int16_t)sensors::pot_duty(s.ch);
      return;
    case Mode::BANGBANG:
      bangbang_mode(s, h);
      return;
    default:
      s.pid.out = 0;
      return;
  }
  run_pid(s, sp, h);
}

// The coils of every channel for one tick (see drive_all_c; on the AVR one kernel call).
__attribute__((always_inline)) static inline uint32_t drive_all(bool pairs) {
#if SG_ASM_KERNELS
  return drive_all_avr(st, cfg::CHANNELS, pairs);
#else
  return drive_all_c(st, cfg::CHANNELS, pairs);
#endif
}

// One control tick of every channel: control law, then coils; the coil outputs are written once, if they changed.
__attribute__((noinline)) bool tick() {
  valve::begin_tick();
  const sensors::detail::Hot* h = sensors::detail::hot;
  for (State* p = st; p != st + cfg::CHANNELS; ++p, ++h) control(*p, *h);
  const uint32_t r = drive_all(exhaust_fitted);  // a pass of its own
  const uint8_t supply = (uint8_t)r, exhaust = (uint8_t)(r >> 8);
  valve::end_tick();
  if (supply != supply_out || exhaust != exhaust_out) {
    supply_out = supply;
    exhaust_out = exhaust;
    platform::set_coils(supply, exhaust);
  }
  return (r >> 16) & 1;
}

// Measured (filtered) pressure.
float pressure(uint8_t ch) { return sensors::pressure(ch); }

// Active setpoint (0 in open-loop modes).
float setpoint(uint8_t ch) { return (float)setpoint_q8(ch) * (1.0f / 256.0f); }

// Setpoint sp (Q6 counts << 16) rounded to a count.
static uint16_t round_count(uint32_t sp) { return sp >= 0xFFFF8000UL ? 0xFFFF : (uint16_t)((sp + 0x8000u) >> 16); }

// Active setpoint in Pa Q8: the commanded pascals once reached, otherwise the count converted back.
int32_t setpoint_q8(uint8_t ch) {
  const State& s = st[ch];
  switch (s.mode) {
    case Mode::BANGBANG:
      return s.target_pa * 256;
    case Mode::PID:
      if (s.sp == (uint32_t)s.target << 16) return s.target_pa * 256;
      return sensors::pa_q8(ch, round_count(s.sp));
    case Mode::TRAJECTORY: {
      if (s.flags & CLIPPED) {
        uint16_t sp = (uint16_t)(s.sp >> 16);
        return sp > s.p_max ? (int32_t)(settings::get(Setting::P_MAX, ch) * 256.0f) : 0;
      }
      if (trajectory::finished(s.u.play)) return trajectory::last_pa(ch) * 256;
      return sensors::pa_q8(ch, round_count(s.sp));
    }
    default:
      return 0;
  }
}

// Supply-valve duty demanded.
uint16_t duty(uint8_t ch) { return st[ch].mode == Mode::VENT || st[ch].pid.out <= 0 ? 0 : (uint16_t)st[ch].pid.out; }

// True when the last setpoint was clipped.
bool clipped(uint8_t ch) { return st[ch].flags & CLIPPED; }

// True while the supply coil is energised.
bool supply_open(uint8_t ch) { return st[ch].supply.open(); }

}  // namespace channel
