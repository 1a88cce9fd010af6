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

enum Flag : uint8_t { BB_FILL = 1, BB_VENT = 2, BB_MASK = 3, CLIPPED = 4, STARTED = 8 };

// Everything one channel's tick touches, in one place (one struct: the tick walks it with one pointer).
struct State {
  uint32_t sp;          // active setpoint: Q6 counts << 16 (rate-limited / trajectory)
  int32_t integral;     // PID integrator, duty Q14
  int32_t target_pa;    // commanded setpoint (PID, BANGBANG), Pa, after the clip: what is reported
  uint16_t target;      // the same in Q6 counts
  union {
    uint32_t step;      // PID: rate limit per tick (Q6 counts << 16, 0 = none); BANGBANG: half band (counts)
    trajectory::Play play;
  } u;
  int16_t out;          // controller output: -10000 (exhaust fully open) .. 10000 (supply fully open); DUTY: the duty
  uint8_t mode;
  uint8_t flags;
  valve::Driver supply;
  valve::Driver exhaust;
  // Fixed-point constants derived from the settings by configure().
  pid::Gains gains;
  uint16_t p_max;       // count of p_max
  uint16_t zero;        // count of 0 Pa (the lowest setpoint), cached: the tick needs it every tick
};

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
    s.integral = 0;
    s.target_pa = 0;
    s.target = sensors::zero_count(c);
    s.u.step = 0;
    s.supply.reset();
    s.exhaust.reset();
    s.out = 0;
    s.mode = Mode::VENT;
    s.flags = 0;
  }
}

// Mode-dependent constant of channel ch from its settings: the PID rate limit or the bang-bang half band.
static void configure_step(uint8_t ch) {
  State& s = st[ch];
  float cpp = 1.0f / sensors::pa_per_count(ch);  // counts per Pa
  if (s.mode == Mode::PID) {
    float rate = settings::get(Setting::RATE_LIMIT, ch);
    float q = rate * cpp * (65536.0f / cfg::TICK_HZ);
    s.u.step = !(rate > 0.0f) ? 0 : q >= 4.0e9f ? 0xFFFFFFFFUL : q < 1.0f ? 1 : (uint32_t)(q + 0.5f);
  } else if (s.mode == Mode::BANGBANG) {
    float half = 0.5f * settings::get(Setting::BAND, ch) * cpp;
    s.u.step = half >= 65535.0f ? 65535 : (uint32_t)(half + 0.5f);
  }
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
    d.gains = pid::make(settings::get(Setting::KP, c), settings::get(Setting::KI, c), settings::get(Setting::KD, c),
                        settings::get(Setting::KFF, c), sensors::pa_per_count(c), dt);
    d.p_max = sensors::count_for_pa(c, settings::get(Setting::P_MAX, c));
    d.zero = sensors::zero_count(c);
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
    s.integral = 0;
    s.flags &= (uint8_t)~(STARTED | BB_MASK);  // also restarts the rate limiter from the measured pressure
  }
  s.mode = m;
  if (m == Mode::VENT) s.out = 0;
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
  st[ch].out = (int16_t)d;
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

// a - b saturated to int16, in 16-bit arithmetic (no widening to 32 bits).
static inline int16_t diff_sat16(uint16_t a, uint16_t b) {
  if (a >= b) {
    uint16_t d = (uint16_t)(a - b);
    return d > 32767u ? (int16_t)32767 : (int16_t)d;
  }
  uint16_t d = (uint16_t)(b - a);
  return d >= 32768u ? (int16_t)-32768 : (int16_t)-(int16_t)d;
}

// PID update of channel c towards count sp from the filtered reading y.
__attribute__((always_inline)) static inline void run_pid(uint8_t c, State& s, uint16_t sp, uint16_t y) {
  const State& d = s;
  uint16_t ff = 0;
  if (d.gains.m[pid::KFF]) {
    uint16_t zero = s.zero;
    if (sp > zero) ff = (uint16_t)(sp - zero);
  }
  bool started = s.flags & STARTED;
  s.out = pid::step(s.integral, d.gains, diff_sat16(sp, y), sensors::delta(c), ff, started, exhaust_fitted);
  s.flags |= STARTED;
}

// Channel c's control law for one tick.
__attribute__((always_inline)) static inline void control(uint8_t c, State& s) {
  uint16_t y = sensors::count(c);
  switch (s.mode) {
    case Mode::DUTY:
      break;  // out holds the commanded duty
    case Mode::POT_DUTY:
      s.out = (int16_t)sensors::pot_duty(c);
      break;
    case Mode::BANGBANG: {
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
      s.out = b == BB_FILL ? (int16_t)DUTY_FULL : b == BB_VENT ? -(int16_t)DUTY_FULL : 0;
      break;
    }
    case Mode::PID: {
      uint32_t target = (uint32_t)s.target << 16;
      uint32_t step = s.u.step;
      if (step == 0) {
        s.sp = target;
      } else {
        if (!(s.flags & STARTED)) {  // ramp from the finger
          uint16_t zero = s.zero;
          uint16_t from = y < zero ? zero : y > s.p_max ? s.p_max : y;
          s.sp = (uint32_t)from << 16;
        }
        uint32_t sp = s.sp;
        if (sp < target) {
          s.sp = target - sp > step ? sp + step : target;
        } else if (sp > target) {
          s.sp = sp - target > step ? sp - step : target;
        }
      }
      run_pid(c, s, (uint16_t)(s.sp >> 16), y);
      break;
    }
    case Mode::TRAJECTORY: {
      trajectory::advance(s.u.play, c, s.sp);
      uint16_t sp = (uint16_t)(s.sp >> 16);
      const State& d = s;
      uint16_t zero = s.zero;
      bool high = sp > d.p_max, low = sp < zero;
      s.flags = (uint8_t)((s.flags & ~CLIPPED) | (high || low ? CLIPPED : 0));
      run_pid(c, s, high ? d.p_max : low ? zero : sp, y);
      break;
    }
    default:
      s.out = 0;
      break;
  }
}

// Channel number of a one-bit mask (only on an output change).
static uint8_t channel_of(uint8_t bit) {
  uint8_t c = 0;
  while (bit >>= 1) ++c;
  return c;
}

// Steps both coil drivers of channel c (bit = 1 << c) one tick and writes the outputs that changed.
__attribute__((always_inline)) static inline void drive(uint8_t bit, State& s) {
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
  if (supply != ((supply_out & bit) != 0)) {  // outputs are written only when they change
    supply_out ^= bit;
    platform::set_valve(channel_of(bit), supply);
  }
  if (exhaust != ((exhaust_out & bit) != 0)) {
    exhaust_out ^= bit;
    platform::set_exhaust(channel_of(bit), exhaust);
  }
}

// One control tick of every channel: control law, then coils, in one pass over the channel's state.
__attribute__((noinline)) bool tick() {
  valve::begin_tick();
  bool demand = false;
  State* p = st;
  uint8_t bit = 1;
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c, ++p, bit = (uint8_t)(bit << 1)) {
    State& s = *p;
    control(c, s);
    drive(bit, s);
    demand = demand || s.supply.open() || (s.mode != Mode::VENT && s.out > 0);
  }
  valve::end_tick();
  return demand;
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
uint16_t duty(uint8_t ch) { return st[ch].mode == Mode::VENT || st[ch].out <= 0 ? 0 : (uint16_t)st[ch].out; }

// True when the last setpoint was clipped.
bool clipped(uint8_t ch) { return st[ch].flags & CLIPPED; }

// True while the supply coil is energised.
bool supply_open(uint8_t ch) { return st[ch].supply.open(); }

}  // namespace channel
