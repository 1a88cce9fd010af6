// Every mode's step response on the test plant, anti-windup, rate limit, trajectory timing, valve PWM, pump.
#include <math.h>

#include <algorithm>
#include <vector>

#include "app.h"

#include "channel.h"
#include "check.h"
#include "generated/protocol.h"
#include "host_link.h"
#include "pid.h"
#include "pump.h"
#include "recip.h"
#include "systick.h"
#include "test_platform.h"
#include "trajectory.h"
#include "valve_pwm.h"

using namespace proto;
using host::Bytes;
using host::payload;

// A slower test plant so 20 Hz valve PWM gives a modest ripple.
static void slow_plant() {
  sim::plant.tau_fill = 0.5;
  sim::plant.tau_vent = 0.4;
}

// Milliseconds from tick start_tick to channel ch's last control update (the setpoint it reports is sampled
// there: every cfg::CONTROL_TICKS ticks, on the tick numbers equal to ch modulo CONTROL_TICKS); -1 before it.
static int32_t ms_at_update(uint32_t start_tick, uint8_t ch) {
  uint32_t now = systick::ticks();
  uint32_t u = now - (now + cfg::CONTROL_TICKS - ch % cfg::CONTROL_TICKS) % cfg::CONTROL_TICKS;
  return u > start_tick ? (int32_t)(u - start_tick) : -1;
}

// Mean, min and max of a pressure.
struct Span {
  double mean, lo, hi;
};
// Mean, min and max of channel ch's true pressure over n ticks.
static Span observe(uint8_t ch, uint32_t n) {
  Span s{0, 1e12, -1e12};
  for (uint32_t i = 0; i < n; ++i) {
    sim::step();
    double p = sim::plant.p[ch];
    s.mean += p / n;
    s.lo = std::min(s.lo, p);
    s.hi = std::max(s.hi, p);
  }
  return s;
}

TEST(mode_vent) {
  sim::plant.p[0] = 300000;
  CHECK(host::command(MSG_SET_MODE, {0, Mode::VENT}) == Status::OK);
  sim::run(1000);
  CHECK(sim::plant.p[0] < 1000);
  CHECK(!sim::out.valve[0] && !sim::out.exhaust[0]);
}

TEST(mode_duty_step_and_pwm) {
  slow_plant();
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0, 5000})) == Status::OK);
  CHECK(channel::mode(0) == Mode::DUTY);
  sim::run(3000);
  // 50 % duty at 20 Hz: count coil edges and on-time over one second.
  int rising = 0, on = 0;
  bool last = sim::out.valve[0];
  for (int i = 0; i < 1000; ++i) {
    sim::step();
    if (sim::out.valve[0] && !last) ++rising;
    on += sim::out.valve[0];
    last = sim::out.valve[0];
  }
  CHECK_MSG(rising == 20, "rising=%d", rising);
  CHECK_MSG(abs(on - 500) <= 20, "on=%d", on);
  Span s = observe(0, 1000);
  // Equilibrium of the test plant at d = 0.5: d Ps / tf / (d / tf + (1 - d) / tv) = 266.7 kPa.
  CHECK_MSG(fabs(s.mean - 266667) < 10000, "mean=%.0f", s.mean);
  note("duty50_mean_kPa", s.mean / 1000);
  note("ripple_kPa", (s.hi - s.lo) / 1000);
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0, 10001})) == Status::OUT_OF_RANGE);
}

TEST(mode_pot_duty) {
  slow_plant();
  sim::plant.pot[1] = 1023;
  CHECK(host::command(MSG_SET_MODE, {1, Mode::POT_DUTY}) == Status::OK);
  sim::run(20);
  CHECK(channel::duty(1) == 10000);
  sim::plant.pot[1] = 512;
  sim::run(20);
  CHECK(abs((int)channel::duty(1) - 5010) < 60);
  sim::plant.pot[1] = 0;
  sim::run(20);
  CHECK(channel::duty(1) == 0);
}

TEST(mode_bangbang) {
  slow_plant();
  CHECK(host::command(MSG_SET_BANGBANG, payload(SetBangbangMsg{0, 200000, 20000})) == Status::OK);
  sim::run(3000);
  Span s = observe(0, 2000);
  CHECK_MSG(s.lo > 185000 && s.hi < 215000, "lo=%.0f hi=%.0f", s.lo, s.hi);
  CHECK(fabs(s.mean - 200000) < 6000);
  note("bb_lo_kPa", s.lo / 1000);
  note("bb_hi_kPa", s.hi / 1000);
}

TEST(mode_bangbang_exhaust_holds) {
  slow_plant();
  CHECK(host::set_setting(Setting::EXHAUST_VALVE, 0xFF, 1.0f) == Status::OK);
  CHECK(host::command(MSG_SET_BANGBANG, payload(SetBangbangMsg{0, 200000, 20000})) == Status::OK);
  sim::run(3000);
  int switches = 0;
  bool last = sim::out.valve[0];
  Span s{0, 1e12, -1e12};
  for (int i = 0; i < 2000; ++i) {
    sim::step();
    s.lo = std::min(s.lo, sim::plant.p[0]);
    s.hi = std::max(s.hi, sim::plant.p[0]);
    switches += sim::out.valve[0] != last;
    last = sim::out.valve[0];
  }
  CHECK_MSG(s.lo > 190000 && s.hi < 212000, "lo=%.0f hi=%.0f", s.lo, s.hi);
  CHECK_MSG(switches == 0, "switches=%d", switches);  // sealed: no leak, so it holds without switching
  CHECK(sim::out.exhaust[0]);
}

TEST(mode_pid_step) {
  slow_plant();
  CHECK(host::command(MSG_SET_PRESSURE, payload(SetPressureMsg{0, 200000})) == Status::OK);
  CHECK(channel::mode(0) == Mode::PID);
  uint32_t settle = 0;
  for (uint32_t t = 0; t < 5000; ++t) {
    sim::step();
    if (fabs(sim::plant.p[0] - 200000) > 25000) settle = t;
  }
  Span s = observe(0, 1000);
  CHECK_MSG(fabs(s.mean - 200000) < 5000, "mean=%.0f", s.mean);
  CHECK_MSG(settle < 2500, "settle=%u", settle);
  note("pid_settle_ms", settle);
  note("pid_mean_kPa", s.mean / 1000);
  // A second channel is independent.
  CHECK(sim::plant.p[1] < 1000);
}

TEST(mode_pid_exhaust_valve) {
  slow_plant();
  sim::plant.leak_tau = 5.0;
  CHECK(host::set_setting(Setting::EXHAUST_VALVE, 0xFF, 1.0f) == Status::OK);
  CHECK(host::command(MSG_SET_PRESSURE, payload(SetPressureMsg{2, 150000})) == Status::OK);
  sim::run(4000);
  Span s = observe(2, 1000);
  CHECK_MSG(fabs(s.mean - 150000) < 5000, "mean=%.0f", s.mean);
  CHECK(host::command(MSG_SET_PRESSURE, payload(SetPressureMsg{2, 80000})) == Status::OK);
  sim::run(3000);
  s = observe(2, 1000);
  CHECK_MSG(fabs(s.mean - 80000) < 5000, "mean=%.0f", s.mean);
}

TEST(pid_anti_windup) {
  // Fixed-point controller as the tick runs it: 1 ms steps, error and setpoint in Q6 counts (here 3 Pa a count).
  pid::Gains g = pid::make(2e-5f, 2e-4f, 0.0f, 0.0f, 3.0f, 0.001f);
  int32_t integral = 0;
  // 10 s saturated high (90 kPa error): a plain integrator would reach ki * e * t = 2e-4 * 9e4 * 10 = 180.
  for (int i = 0; i < 10000; ++i) pid::step(integral, g, 30000, 0, 0, i > 0, false);
  CHECK(integral <= pid::FULL_Q);
  // Error reverses: the output must leave saturation on the first step.
  int16_t u = pid::step(integral, g, -30000, 0, 0, true, false);
  CHECK_MSG(u < 10000, "u=%d", u);
  // Saturated low: the integral may not go below the output minimum.
  for (int i = 0; i < 10000; ++i) pid::step(integral, g, -30000, 0, 0, true, false);
  CHECK(integral >= 0);
  // Plant level: an unreachable setpoint for 5 s, then a reachable one: small overshoot.
  slow_plant();
  sim::plant.supply_pa = 250000;
  CHECK(host::command(MSG_SET_PRESSURE, payload(SetPressureMsg{0, 400000})) == Status::OK);
  sim::run(5000);
  CHECK(host::command(MSG_SET_PRESSURE, payload(SetPressureMsg{0, 150000})) == Status::OK);
  double peak = 0;
  for (int i = 0; i < 3000; ++i) {
    sim::step();
    if (i > 1500) peak = std::max(peak, sim::plant.p[0]);
  }
  CHECK_MSG(peak < 170000, "peak=%.0f", peak);
}

TEST(pid_feed_forward_and_derivative) {
  pid::Gains g = pid::make(0.0f, 0.0f, 0.0f, 2e-6f, 3.0f, 0.001f);
  int32_t integral = 0;
  CHECK(abs(pid::step(integral, g, 0, 0, 100000 / 3, true, true) - 2000) <= 1);  // 2e-6 * 100 kPa = 0.2
  // Derivative on measurement, 1 Pa per count: rising 1000 Pa in 1 ms = 1 MPa/s -> -kd * 1e6 = -0.1.
  pid::Gains d = pid::make(0.0f, 0.0f, 1e-7f, 0.0f, 1.0f, 0.001f);
  integral = 0;
  CHECK(pid::step(integral, d, 0, 1000, 0, false, true) == 0);  // first step: no derivative kick
  CHECK(abs(pid::step(integral, d, 0, 1000, 0, true, true) + 1000) <= 1);
  // Gains keep their value through the mantissa/scale encoding (relative error below 2^-8 above 1 unit).
  pid::Gains k = pid::make(2e-5f, 2e-4f, 1e-6f, 3e-7f, 11.92f, 0.001f);
  const float unit = 11.92f * 10000.0f * 16384.0f;
  const float want[4] = {2e-5f * unit, 2e-4f * 0.001f * unit, 1e-6f / 0.001f * unit, 3e-7f * unit};
  for (uint8_t i = 0; i < 4; ++i) CHECK_MSG(fabs(pid::value(k, i) / want[i] - 1.0f) < 0.004f, "gain %u", i);
}

TEST(pid_fixed_point_saturates) {
  // mul_sat against 64-bit products: exact (floor for the 2^-8 scale) below TERM_MAX, saturated above.
  uint32_t x = 12345;
  bool ok = true, ok_u = true;
  for (int i = 0; i < 200000; ++i) {
    x = x * 1103515245u + 12345u;
    int16_t e = (int16_t)(x >> 16);
    x = x * 1103515245u + 12345u;
    uint16_t m = (uint16_t)(x >> 16);
    uint8_t s = (uint8_t)(x & 3);
    int64_t p = (int64_t)e * m, want = s == 0 ? (p >= 0 ? p / 256 : -((-p + 255) / 256)) : p * ((int64_t)1 << (8 * (s - 1)));
    if (want > pid::TERM_MAX) want = pid::TERM_MAX;
    if (want < -pid::TERM_MAX) want = -pid::TERM_MAX;
    ok = ok && pid::mul_sat(e, m, s) == want;
    uint16_t a = (uint16_t)e;
    int64_t pu = (int64_t)a * m, want_u = s == 0 ? pu / 256 : pu * ((int64_t)1 << (8 * (s - 1)));
    if (want_u > pid::TERM_MAX) want_u = pid::TERM_MAX;
    ok_u = ok_u && pid::mul_sat_u(a, m, s) == want_u;
  }
  CHECK(ok);
  CHECK(ok_u);
  CHECK(pid::mul_sat(-32768, 65535, 3) == -pid::TERM_MAX && pid::mul_sat(32767, 1, 1) == 32767);
  // The largest settings convert without overflow and drive the output to its limits.
  pid::Gains big = pid::make(1.0f, 10.0f, 1.0f, 1.0f, 763.0f, 0.001f);
  int32_t integral = 0;
  CHECK(pid::step(integral, big, 32767, 32767, 65535, true, true) == 10000);
  CHECK(pid::step(integral, big, -32768, 32767, 0, true, true) == -10000);  // error and rising pressure both push down
}

TEST(recip_matches_division) {
  // The trajectory's division-free slope: never above mag * 2^16 / d, relative error below 2^-12, for every d.
  bool below = true, close = true;
  const uint16_t mags[] = {1, 7, 255, 1000, 32768, 65535};
  for (uint32_t d = 1; d <= 65535; ++d) {
    for (uint16_t mag : mags) {
      uint64_t want = ((uint64_t)mag << 16) / d;
      uint32_t r = recip::scaled(mag, (uint16_t)d);
      below = below && r <= want;
      close = close && want - r <= (want >> 12) + 1;
    }
  }
  CHECK(below);
  CHECK(close);
}

TEST(pid_rate_limit) {
  slow_plant();
  CHECK(host::set_setting(Setting::RATE_LIMIT, 0, 100000.0f) == Status::OK);  // 100 kPa/s
  CHECK(host::command(MSG_SET_PRESSURE, payload(SetPressureMsg{0, 200000})) == Status::OK);
  sim::run(500);
  float sp = channel::setpoint(0);
  CHECK_MSG(fabs(sp - 50000.0f) < 2000.0f, "sp=%f", sp);  // 0.5 s at 100 kPa/s
  sim::run(2000);
  CHECK(channel::setpoint(0) == 200000.0f);
}

TEST(trajectory_timing_and_loops) {
  slow_plant();
  // 0 ms: 0 Pa, 1000 ms: 200 kPa, 1500 ms: 200 kPa, 2000 ms: 50 kPa.
  const uint32_t t[] = {0, 1000, 1500, 2000};
  const int32_t p[] = {0, 200000, 200000, 50000};
  CHECK(host::command(MSG_TRAJECTORY_CLEAR, {0}) == Status::OK);
  for (uint8_t i = 0; i < 4; ++i)
    CHECK(host::command(MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{0, i, t[i], p[i]})) == Status::OK);
  CHECK(trajectory::count(0) == 4);
  CHECK(host::command(MSG_TRAJECTORY_START, payload(TrajectoryStartMsg{0x01, 2})) == Status::OK);
  // The command is acted on inside a poll; the profile advances every 1 ms and the channel's control update
  // samples it every CONTROL_TICKS ms: the setpoint reported is the profile at the time of the last update.
  const uint32_t t0 = systick::ticks();
  double worst = 0;
  for (uint32_t k = 1; k <= 4200; ++k) {
    sim::step();
    int32_t u = ms_at_update(t0, 0);
    if (u < 1) continue;
    uint32_t tl = (uint32_t)u % 2000;  // time into the loop
    double want = tl <= 1000 ? 200.0 * tl : tl <= 1500 ? 200000.0 : 200000.0 - 300.0 * (tl - 1500);
    if (u >= 4000) want = 50000.0;  // two loops done: hold the last point
    worst = std::max(worst, fabs(channel::setpoint(0) - want));
  }
  // Sampled on the exact millisecond: only the 32 Pa storage step and fixed-point rounding remain
  // (the first segment starts from the measured pressure, ~0 here).
  CHECK_MSG(worst <= 64, "worst=%.0f", worst);
  CHECK(channel::mode(0) == Mode::TRAJECTORY && !channel::playing(0));
  CHECK(fabs(channel::setpoint(0) - 50000.0f) <= 16.0f);  // points are stored in 32 Pa steps
  note("trajectory_worst_setpoint_error_Pa", worst);
}

// Plays a 5 ms-segment profile on channel 0 for 30 ticks; ticks first_skip..last_skip run without the main loop
// (no prepare()); returns the setpoints and whether the next segment was prepared just before tick 10.
static std::vector<float> play_short_segments(int first_skip, int last_skip, bool& ready_before_10) {
  sim::reset(true);
  sim::boot();
  const uint32_t t[] = {0, 5, 10, 15, 20};
  const int32_t p[] = {0, 50000, 100000, 20000, 60000};
  CHECK(host::command(MSG_TRAJECTORY_CLEAR, {0}) == Status::OK);
  for (uint8_t i = 0; i < 5; ++i)
    CHECK(host::command(MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{0, i, t[i], p[i]})) == Status::OK);
  CHECK(host::command(MSG_TRAJECTORY_START, payload(TrajectoryStartMsg{0x01, 1})) == Status::OK);
  std::vector<float> sp;
  for (int k = 1; k <= 30; ++k) {
    if (k == 10) ready_before_10 = channel::next_segment_ready(0);
    if (k >= first_skip && k <= last_skip) {
      ++sim::now_ticks;
      app::tick();  // the main loop does not run: nothing prepares the next segment
    } else {
      sim::step();
    }
    sp.push_back(channel::setpoint(0));
  }
  return sp;
}

TEST(trajectory_boundary_prepared_outside_tick) {
  bool ready = false;
  std::vector<float> ref = play_short_segments(0, -1, ready);
  CHECK(ready);  // normally the main loop prepared the segment that starts at tick 10
  // Unprepared at the boundary: the tick holds the end point, the main loop prepares it, the next tick swaps it in.
  std::vector<float> held = play_short_segments(5, 9, ready);
  CHECK(!ready);
  // Unprepared for two ticks: the second converts the segment itself (slow path).
  std::vector<float> slow = play_short_segments(5, 11, ready);
  CHECK(!ready);
  float worst_held = 0, worst_slow = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    worst_held = std::max(worst_held, fabsf(held[i] - ref[i]));
    worst_slow = std::max(worst_slow, fabsf(slow[i] - ref[i]));
  }
  // The hold sits exactly on the boundary point and the timing is kept: the profiles are identical.
  CHECK_MSG(worst_held == 0.0f && worst_slow == 0.0f, "held %f slow %f", worst_held, worst_slow);
  // Channel 0 updates on the tick numbers divisible by CONTROL_TICKS (4): ticks 8 and 12 after the start (ref[7],
  // ref[11]) sample the profile at 8 ms (80 kPa) and 12 ms (68 kPa).
  static_assert(cfg::CONTROL_TICKS == 4, "the sample points below assume 4");
  CHECK_MSG(fabsf(ref[7] - 80000.0f) <= 64.0f && fabsf(ref[11] - 68000.0f) <= 64.0f, "%f %f", ref[7], ref[11]);
  CHECK(fabsf(ref[29] - 60000.0f) <= 32.0f);
}

TEST(trajectory_rules) {
  CHECK(host::command(MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{0, 1, 100, 1000})) == Status::TRAJECTORY_INVALID);
  CHECK(host::command(MSG_TRAJECTORY_START, payload(TrajectoryStartMsg{0x01, 1})) == Status::TRAJECTORY_INVALID);
  for (uint8_t i = 0; i < 64; ++i)
    CHECK(host::command(MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{1, i, 10u * i, 1000 * i})) == Status::OK);
  CHECK(trajectory::count(1) == 64);
  CHECK(host::command(MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{1, 64, 700, 0})) == Status::TRAJECTORY_FULL);
  // Retrying the last point unchanged is accepted; changed it is refused.
  CHECK(host::command(MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{1, 63, 630, 63000})) == Status::OK);
  CHECK(host::command(MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{1, 63, 631, 63000})) == Status::TRAJECTORY_INVALID);
  CHECK(host::command(MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{2, 0, 70000, 0})) == Status::OUT_OF_RANGE);
  CHECK(host::command(MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{2, 0, 0, 2000000})) == Status::OUT_OF_RANGE);
  CHECK(host::command(MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{9, 0, 0, 0})) == Status::BAD_CHANNEL);
  CHECK(host::command(MSG_TRAJECTORY_START, payload(TrajectoryStartMsg{0x02, 0})) == Status::OK);
  CHECK(host::command(MSG_TRAJECTORY_CLEAR, {1}) == Status::BUSY);  // playing (loops forever)
  CHECK(host::command(MSG_TRAJECTORY_START, payload(TrajectoryStartMsg{0x10, 0})) == Status::BAD_CHANNEL);
  CHECK(host::command(MSG_SET_MODE, {1, Mode::VENT}) == Status::OK);
  CHECK(host::command(MSG_TRAJECTORY_CLEAR, {0xFF}) == Status::OK);
  CHECK(trajectory::count(1) == 0);
}

TEST(valve_min_pulse) {
  // Duty too small for a 4 ms pulse at 20 Hz: rounded to 0 or to the minimum, never shorter.
  CHECK(valve::on_ticks_for(200, 50, 4) == 0);   // 1 tick -> 0
  CHECK(valve::on_ticks_for(300, 50, 4) == 4);   // 1.5 -> 2 -> min 4
  CHECK(valve::on_ticks_for(500, 50, 4) == 4);   // 2.5 -> 3 -> min 4
  CHECK(valve::on_ticks_for(9500, 50, 4) == 46); // off 2.5 -> 3 -> 4 off
  CHECK(valve::on_ticks_for(9800, 50, 4) == 50); // off 1 -> full on
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0, 500})) == Status::OK);
  int run = 0, shortest = 1000;
  bool last = false;
  for (int i = 0; i < 2000; ++i) {
    sim::step();
    bool v = sim::out.valve[0];
    if (v == last) {
      ++run;
    } else {
      if (i > 10) shortest = std::min(shortest, run);
      run = 1;
      last = v;
    }
  }
  CHECK_MSG(shortest >= 4, "shortest=%d", shortest);
}

TEST(valve_periods_staggered_across_channels) {
  // Every channel at 30 % duty (15 of 50 ticks): the periods of consecutive channels start period / CHANNELS
  // ticks apart, the last channel first; each channel still gets its duty.
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0xFF, 3000})) == Status::OK);
  const uint16_t period = valve::timing().period, stagger = valve::timing().stagger;
  CHECK(stagger == period / cfg::CHANNELS);
  int rise[cfg::CHANNELS], on[cfg::CHANNELS] = {};
  bool last[cfg::CHANNELS] = {};
  for (int c = 0; c < cfg::CHANNELS; ++c) rise[c] = -1;
  for (int i = 0; i < 4 * period; ++i) {
    sim::step();
    for (int c = 0; c < cfg::CHANNELS; ++c) {
      bool v = sim::out.valve[c];
      if (i >= 2 * period) {
        on[c] += v;
        if (v && !last[c] && rise[c] < 0) rise[c] = i;
      }
      last[c] = v;
    }
  }
  for (int c = 0; c + 1 < cfg::CHANNELS; ++c) {
    int lag = ((rise[c] - rise[c + 1]) % period + period) % period;
    CHECK_MSG(lag == stagger, "channel %d opens %d ticks after channel %d (stagger %d)", c, lag, c + 1, stagger);
  }
  for (int c = 0; c < cfg::CHANNELS; ++c) CHECK_MSG(on[c] == 2 * 15, "channel %d on %d of %d", c, on[c], 2 * period);
}

TEST(valve_hit_and_hold) {
  CHECK(host::set_setting(Setting::HIT_TIME, 0xFF, 0.010f) == Status::OK);
  CHECK(host::set_setting(Setting::HOLD_DUTY, 0xFF, 0.5f) == Status::OK);
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0, 10000})) == Status::OK);
  int first_on = -1, on_hit = 0, on_hold = 0;
  for (int i = 0; i < 200; ++i) {
    sim::step();
    if (first_on < 0 && sim::out.valve[0]) first_on = i;
    if (first_on >= 0 && i - first_on < 10) on_hit += sim::out.valve[0];
    if (first_on >= 0 && i - first_on >= 10 && i - first_on < 110) on_hold += sim::out.valve[0];
  }
  CHECK(on_hit == 10);
  CHECK_MSG(abs(on_hold - 50) <= 1, "on_hold=%d", on_hold);
  CHECK(channel::supply_open(0));
}

TEST(pump_on_demand_idle_timeout) {
  CHECK(sim::out.pump == 0);
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0, 3000})) == Status::OK);
  sim::run(5);
  CHECK(sim::out.pump == 255);
  CHECK(host::command(MSG_SET_MODE, {0, Mode::VENT}) == Status::OK);
  sim::run(1900);
  CHECK(sim::out.pump == 255);  // pump_idle = 2 s
  sim::run(200);
  CHECK(sim::out.pump == 0);
  CHECK(host::set_setting(Setting::PUMP_DUTY, 0xFF, 0.5f) == Status::OK);
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0, 3000})) == Status::OK);
  sim::run(5);
  CHECK(sim::out.pump == 128);
}

TEST(pump_supply_hysteresis) {
  CHECK(host::set_setting(Setting::SUPPLY_FITTED, 0xFF, 1.0f) == Status::OK);
  sim::plant.supply_sensor_pa = 450000;  // between on (400 kPa) and off (550 kPa): starts off
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0, 3000})) == Status::OK);
  sim::run(10);
  CHECK(sim::out.pump == 0);
  sim::plant.supply_sensor_pa = 350000;
  sim::run(10);
  CHECK(sim::out.pump == 255);
  sim::plant.supply_sensor_pa = 500000;  // inside the band: stays on
  sim::run(10);
  CHECK(sim::out.pump == 255);
  sim::plant.supply_sensor_pa = 600000;
  sim::run(10);
  CHECK(sim::out.pump == 0);
}

TEST(valve_fast_on_ticks_matches_division) {
  // The tick's multiply-and-shift on-time must agree with the plain division (within one tick of rounding).
  // With a minimum pulse the results must still respect it.
  const float freqs[] = {1.0f, 7.0f, 20.0f, 33.0f, 100.0f, 250.0f};
  int worst = 0;
  bool pulses_ok = true;
  for (float min_pulse : {0.0f, 0.004f}) {
    CHECK(host::set_setting(Setting::MIN_PULSE, 0xFF, min_pulse) == Status::OK);
    for (float hz : freqs) {
      CHECK(host::set_setting(Setting::PWM_HZ, 0xFF, hz) == Status::OK);
      const valve::Timing& t = valve::timing();
      for (uint32_t d = 0; d <= 10000; d += 7) {
        int a = valve::on_ticks_fast((uint16_t)d), b = valve::on_ticks_for((uint16_t)d, t.period, t.min_pulse);
        if (min_pulse == 0.0f) worst = std::max(worst, abs(a - b));
        bool ok = a == 0 || a == t.period || (a >= t.min_pulse && t.period - a >= t.min_pulse);
        pulses_ok = pulses_ok && ok;
      }
    }
  }
  CHECK_MSG(worst <= 1, "worst=%d", worst);
  CHECK(pulses_ok);
}
