#include "channel.h"

#include "generated/protocol.h"
#include "pid.h"
#include "platform.h"
#include "sensors.h"
#include "settings.h"
#include "trajectory.h"
#include "valve_pwm.h"

namespace channel {

using namespace proto;
using valve::DUTY_FULL;

enum BangState : uint8_t { BB_HOLD = 0, BB_FILL = 1, BB_VENT = 2 };

struct State {
  float target;        // commanded setpoint, Pa
  float sp;            // active (rate-limited / trajectory) setpoint, Pa
  float p;             // last pressure, Pa
  pid::State pid;
  valve::Driver supply;
  valve::Driver exhaust;
  int16_t out;         // controller output: -10000 (exhaust fully open) .. 10000 (supply fully open); DUTY: the duty
  uint8_t mode;
  uint8_t bang;
  bool clipped;
};

static State st[cfg::CHANNELS];
static bool exhaust_fitted;
static uint8_t supply_out, exhaust_out;  // coil states last written to the platform, bit per channel

// All channels in VENT, controllers and drivers reset.
void reset_all() {
  supply_out = exhaust_out = 0;  // app::init() has just switched every coil off
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    State& s = st[c];
    s.target = s.sp = s.p = 0.0f;
    pid::reset(s.pid);
    s.supply.reset();
    s.exhaust.reset();
    s.out = 0;
    s.mode = Mode::VENT;
    s.bang = BB_HOLD;
    s.clipped = false;
  }
}

// Recomputes cached settings; a lowered p_max clips the running setpoints at once.
void configure() {
  exhaust_fitted = settings::get(Setting::EXHAUST_VALVE) >= 0.5f;
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    float pmax = settings::get(Setting::P_MAX, c);
    if (st[c].target > pmax) {
      st[c].target = pmax;
      st[c].clipped = true;
    }
  }
}

// Current mode of channel ch.
uint8_t mode(uint8_t ch) { return st[ch].mode; }

// Clips a setpoint to [0, p_max] and records whether it was clipped.
static float clip(uint8_t ch, float pa) {
  float pmax = settings::get(Setting::P_MAX, ch);
  st[ch].clipped = pa > pmax || pa < 0.0f;
  if (pa > pmax) return pmax;
  if (pa < 0.0f) return 0.0f;
  return pa;
}

// Switches mode.
void set_mode(uint8_t ch, uint8_t m) {
  State& s = st[ch];
  if (m != s.mode) {
    pid::reset(s.pid);  // also restarts the rate limiter from the measured pressure
    s.bang = BB_HOLD;
  }
  s.mode = m;
  if (m == Mode::VENT) s.out = 0;
}

// PID to pressure pa.
void set_pressure(uint8_t ch, float pa) {
  set_mode(ch, Mode::PID);
  st[ch].target = clip(ch, pa);
}

// Open-loop duty.
void set_duty(uint8_t ch, uint16_t d) {
  set_mode(ch, Mode::DUTY);
  st[ch].out = (int16_t)d;
}

// Bang-bang around a setpoint; the band becomes the channel's `band` setting (RAM; SAVE_SETTINGS persists it).
void set_bangbang(uint8_t ch, float pa, float band) {
  set_mode(ch, Mode::BANGBANG);
  st[ch].target = clip(ch, pa);
  settings::set(Setting::BAND, ch, band);
}

// Starts channel ch's loaded trajectory.
void start_trajectory(uint8_t ch, uint32_t now, uint16_t loops) {
  set_mode(ch, Mode::TRAJECTORY);
  trajectory::start(ch, now, st[ch].p, loops);
}

// Forces VENT.
void force_vent(uint8_t ch) { set_mode(ch, Mode::VENT); }

// Output (-10000..10000) of a duty fraction, rounded.
static int16_t to_out(float u) {
  float q = u * (float)DUTY_FULL;
  return (int16_t)(q >= 0.0f ? q + 0.5f : q - 0.5f);
}

// PID update of channel ch towards s.sp from the previous pressure `prev` to s.p.
static void run_pid(uint8_t ch, State& s, float prev) {
  pid::Gains g;
  g.kp = settings::get(Setting::KP, ch);
  g.ki = settings::get(Setting::KI, ch);
  g.kd = settings::get(Setting::KD, ch);
  g.kff = settings::get(Setting::KFF, ch);
  g.out_max = 1.0f;
  g.out_min = exhaust_fitted ? -1.0f : 0.0f;
  s.out = to_out(pid::step(s.pid, g, s.sp, s.p, prev, cfg::CONTROL_DT));
}

// Bang-bang decision of channel ch around s.sp.
static void run_bangbang(uint8_t ch, State& s) {
  float band = settings::get(Setting::BAND, ch);
  float lo = s.sp - 0.5f * band, hi = s.sp + 0.5f * band;
  if (s.p < lo) {
    s.bang = BB_FILL;
  } else if (s.p > hi) {
    s.bang = exhaust_fitted ? BB_VENT : BB_HOLD;
  } else if (exhaust_fitted && ((s.bang == BB_FILL && s.p >= s.sp) || (s.bang == BB_VENT && s.p <= s.sp))) {
    s.bang = BB_HOLD;  // with a sealed exhaust, stop at the setpoint and hold inside the band
  }
  s.out = s.bang == BB_FILL ? (int16_t)DUTY_FULL : s.bang == BB_VENT ? -(int16_t)DUTY_FULL : 0;
}

// Runs channel ch's control law for one control period.
void control(uint8_t ch, uint32_t now) {
  State& s = st[ch];
  float prev = s.p;
  s.p = sensors::pressure(ch);
  switch (s.mode) {
    case Mode::DUTY:
      break;  // out holds the commanded duty
    case Mode::POT_DUTY:
      s.out = (int16_t)sensors::pot_duty(ch);
      break;
    case Mode::BANGBANG:
      s.sp = s.target;
      run_bangbang(ch, s);
      break;
    case Mode::PID: {
      float rate = settings::get(Setting::RATE_LIMIT, ch);
      if (rate <= 0.0f) {
        s.sp = s.target;
      } else {
        if (!s.pid.started) s.sp = s.p < 0.0f ? 0.0f : s.p;  // ramp from where the finger is
        float step = rate * cfg::CONTROL_DT;
        float diff = s.target - s.sp;
        s.sp = diff > step ? s.sp + step : diff < -step ? s.sp - step : s.target;
      }
      run_pid(ch, s, prev);
      break;
    }
    case Mode::TRAJECTORY:
      s.sp = clip(ch, trajectory::evaluate(ch, now));
      run_pid(ch, s, prev);
      break;
    default:
      s.out = 0;
      break;
  }
}

// Steps both coil drivers one tick and writes the outputs.
void drive(uint8_t ch) {
  State& s = st[ch];
  uint16_t supply_duty = s.mode == Mode::VENT || s.out <= 0 ? 0 : (uint16_t)s.out;
  bool supply = s.supply.step(supply_duty);
  bool exhaust = false;
  if (exhaust_fitted) {
    uint16_t exhaust_duty = 0;  // energised fraction of the exhaust coil (energised = sealed)
    if (s.mode == Mode::DUTY || s.mode == Mode::POT_DUTY) {
      exhaust_duty = s.supply.open() ? DUTY_FULL : 0;  // open loop: the pair behaves like one 3/2 valve
    } else if (s.mode != Mode::VENT) {
      exhaust_duty = (uint16_t)(DUTY_FULL - (s.out < 0 ? (uint16_t)(-s.out) : 0));
    }
    exhaust = s.exhaust.step(exhaust_duty);
  }
  uint8_t bit = (uint8_t)(1u << ch);
  if (supply != ((supply_out & bit) != 0)) {  // outputs are written only when they change
    supply_out ^= bit;
    platform::set_valve(ch, supply);
  }
  if (exhaust != ((exhaust_out & bit) != 0)) {
    exhaust_out ^= bit;
    platform::set_exhaust(ch, exhaust);
  }
}

// Last measured pressure.
float pressure(uint8_t ch) { return st[ch].p; }

// Active setpoint (0 in open-loop modes).
float setpoint(uint8_t ch) {
  uint8_t m = st[ch].mode;
  return (m == Mode::PID || m == Mode::TRAJECTORY || m == Mode::BANGBANG) ? st[ch].sp : 0.0f;
}

// Supply-valve duty demanded.
uint16_t duty(uint8_t ch) { return st[ch].mode == Mode::VENT || st[ch].out <= 0 ? 0 : (uint16_t)st[ch].out; }

// True when the last setpoint was clipped.
bool clipped(uint8_t ch) { return st[ch].clipped; }

// True when the channel wants supply air.
bool demands_air(uint8_t ch) { return st[ch].supply.open() || duty(ch) > 0; }

// True while the supply coil is energised.
bool supply_open(uint8_t ch) { return st[ch].supply.open(); }

}  // namespace channel
