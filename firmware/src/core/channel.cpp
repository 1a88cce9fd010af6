#include "channel.h"

#include "channel_state.h"
#include "drive.h"
#include "generated/protocol.h"
#include "modes.h"
#include "pid.h"
#include "platform.h"
#include "sensors.h"
#include "settings.h"
#include "systick.h"
#include "valve_pwm.h"

namespace channel {

using namespace proto;

static State st[cfg::CHANNELS];
static bool pairs;                       // exhaust valves fitted
static uint8_t supply_out, exhaust_out;  // coil states last written to the platform, bit per channel

// The state of channel ch.
State& state(uint8_t ch) { return st[ch]; }

// True when every channel has a 2/2 exhaust valve.
bool exhaust_fitted() { return pairs; }

// All channels in VENT, controllers and drivers reset.
void reset_all() {
  supply_out = exhaust_out = 0;  // app::init() has just switched every coil off
  valve::reset_phase();
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    State& s = st[c];
    s.sp = 0;
    s.pid.integral = 0;
    s.pid.out = 0;
    s.target_pa = 0;
    s.target = sensors::zero_count(c);
    s.supply.reset();
    s.exhaust.reset();
    s.mode = Mode::VENT;
    s.flags = VENTED;
    const ModeOps vent = mode_of(Mode::VENT);
    s.update = vent.update;
    s.setpoint_q8 = vent.setpoint_q8;
    s.pid.flags = pairs ? pid::BIDIRECTIONAL : 0;
    s.ch = c;
  }
}

// Sets the commanded setpoint of s from pascals: clipped to [0, p_max] (flagged), then to counts.
void set_target(State& s, float pa) {
  float pmax = settings::get(Setting::P_MAX, s.ch);
  bool high = pa > pmax, low = pa < 0.0f;
  float v = high ? pmax : low ? 0.0f : pa;
  s.flags = (uint8_t)((s.flags & ~CLIPPED) | (high || low ? CLIPPED : 0));
  s.target_pa = (int32_t)(v + 0.5f);
  s.target = sensors::count_for_pa(s.ch, (float)s.target_pa);
}

// Setpoint count sp of s clipped to [zero, p_max]; the clip is flagged.
uint16_t clip(State& s, uint16_t sp) {
  uint16_t zero = s.zero, pmax = s.p_max;
  bool high = sp > pmax, low = sp < zero;
  s.flags = (uint8_t)((s.flags & ~CLIPPED) | (high || low ? CLIPPED : 0));
  return high ? pmax : low ? zero : sp;
}

// Recomputes the fixed-point constants; a lowered p_max clips the running setpoints at once.
void configure() {
  pairs = settings::get(Setting::EXHAUST_VALVE) >= 0.5f;
  const float dt = (float)cfg::CONTROL_TICKS / cfg::TICK_HZ;
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    State& s = st[c];
    s.pid.gains = pid::make(settings::get(Setting::KP, c), settings::get(Setting::KI, c),
                            settings::get(Setting::KD, c), settings::get(Setting::KFF, c), sensors::pa_per_count(c), dt);
    s.p_max = sensors::count_for_pa(c, settings::get(Setting::P_MAX, c));
    s.zero = s.pid.zero = sensors::zero_count(c);
    s.pid.flags = (uint8_t)((s.pid.flags & pid::DERIVATIVE) | (pairs ? pid::BIDIRECTIONAL : 0));
    if (s.target_pa > settings::get(Setting::P_MAX, c)) {
      set_target(s, (float)s.target_pa);
    } else {
      s.target = sensors::count_for_pa(c, (float)s.target_pa);  // the calibration may have changed
    }
    mode_of(s.mode).configure(s);
  }
}

// Current mode of channel ch.
uint8_t mode(uint8_t ch) { return st[ch].mode; }

// Switches mode: a new mode resets the controller and enters; every switch re-reads the mode's constants.
void set_mode(uint8_t ch, uint8_t m) {
  State& s = st[ch];
  const ModeOps d = mode_of(m);
  if (m != s.mode) {
    s.pid.integral = 0;
    s.pid.flags &= (uint8_t)~pid::DERIVATIVE;  // also restarts the rate limiter from the measured pressure
    s.mode = m;
    s.flags = (uint8_t)((s.flags & ~DRIVE_FLAGS) | d.flags);
    s.update = d.update;
    s.setpoint_q8 = d.setpoint_q8;
    d.enter(s);
  }
  d.configure(s);
}

// Number of modes.
uint8_t mode_count() { return MODE_COUNT; }

// SET_MODE's check of mode m on channel ch.
uint8_t selectable(uint8_t ch, uint8_t m) {
  const ModeOps d = mode_of(m);
  return d.selectable ? d.selectable(ch) : (uint8_t)Status::OK;
}

// SET_MODE: mode m on channel ch.
void select(uint8_t ch, uint8_t m) {
  const ModeOps d = mode_of(m);
  if (d.select) {
    d.select(ch);
  } else {
    set_mode(ch, m);
  }
}

// Forces VENT.
void force_vent(uint8_t ch) { set_mode(ch, Mode::VENT); }

// One tick of every channel: the control update of the channels whose turn it is, then every channel's coils;
// the coil outputs are written once, if they changed.
__attribute__((noinline)) bool tick() {
  const uint8_t now = (uint8_t)systick::ticks();
  for (uint8_t c = now % cfg::CONTROL_TICKS; c < cfg::CHANNELS; c = (uint8_t)(c + cfg::CONTROL_TICKS)) {
    State& s = st[c];
    const uint8_t ticks = (uint8_t)(now - s.stamp);
    s.stamp = now;
    s.update(s, sensors::count(c), ticks);
  }
  valve::begin_tick();
  const uint32_t r = drive_all(st, cfg::CHANNELS, pairs);
  valve::end_tick();
  const uint8_t supply = (uint8_t)r, exhaust = (uint8_t)(r >> 8);
  if (supply != supply_out || exhaust != exhaust_out) {
    supply_out = supply;
    exhaust_out = exhaust;
    platform::set_coils(supply, exhaust);
  }
  return (r >> 16) & 1;
}

// Setpoint sp (Q6 counts << 16) rounded to a count.
static uint16_t round_count(uint32_t sp) { return sp >= 0xFFFF8000UL ? 0xFFFF : (uint16_t)((sp + 0x8000u) >> 16); }

// The setpoint s.sp in Pa Q8.
int32_t sp_q8(const State& s) { return sensors::pa_q8(s.ch, round_count(s.sp)); }

// Active setpoint (0 in open-loop modes).
float setpoint(uint8_t ch) { return (float)setpoint_q8(ch) * (1.0f / 256.0f); }

// Active setpoint in Pa Q8.
int32_t setpoint_q8(uint8_t ch) { return st[ch].setpoint_q8(st[ch]); }

// Supply-valve duty demanded.
uint16_t duty(uint8_t ch) { return (st[ch].flags & VENTED) || st[ch].pid.out <= 0 ? 0 : (uint16_t)st[ch].pid.out; }

// Valve command for telemetry, -10000..10000: the supply-valve duty when > 0; with 2/2 pairs, minus the fraction
// of the period the exhaust valve is open (its coil released; drive) in VENT and the closed-loop modes. In the
// open-loop modes the exhaust follows the supply coil (open = 1 - duty), so the supply duty says both.
int16_t command(uint8_t ch) {
  const State& s = st[ch];
  if (!exhaust_fitted() || s.mode == Mode::DUTY || s.mode == Mode::POT_DUTY) return (int16_t)duty(ch);
  if (s.mode == Mode::VENT) return -(int16_t)valve::DUTY_FULL;
  return s.pid.out;
}

// True when the last setpoint was clipped.
bool clipped(uint8_t ch) { return st[ch].flags & CLIPPED; }

// True while the supply coil is energised.
bool supply_open(uint8_t ch) { return st[ch].supply.open(); }

}  // namespace channel
