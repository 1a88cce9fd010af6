// Boot state, every safety trip, latching, clearing, and refusal in a latched state changing nothing.
#include <math.h>
#include <string.h>

#include <string>

#include "channel.h"
#include "check.h"
#include "config.h"
#include "generated/protocol.h"
#include "host_link.h"
#include "link_counters.h"
#include "safety.h"
#include "settings.h"
#include "telemetry.h"
#include "test_platform.h"
#include "trajectory.h"

using namespace proto;
using host::Bytes;
using host::payload;

static const uint16_t LATCHED_BITS = (1 << Fault::LINK_LOST) | (1 << Fault::ESTOP_INPUT) |
                                     (1 << Fault::ESTOP_COMMAND) | (1 << Fault::OVERPRESSURE);

// True when every coil is off and the pump stopped.
static bool all_safe() {
  bool safe = sim::out.pump == 0;
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) safe = safe && !sim::out.valve[c] && !sim::out.exhaust[c];
  return safe;
}

// Every channel in VENT.
static bool all_vent() {
  bool v = true;
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) v = v && channel::mode(c) == Mode::VENT;
  return v;
}

// Inflates every channel with duty commands.
static void all_active() {
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c)
    CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{c, 6000})) == Status::OK);
  sim::run(50);
}

TEST(boot_safe_and_identify) {
  CHECK(all_safe() && all_vent());
  sim::run(3);  // the boot IDENTIFY (29 B) leaves the UART at 25 B per tick
  int bad = 0;
  std::vector<host::Reply> rs = host::take_replies(&bad);
  CHECK(bad == 0);
  bool found = false;
  for (const host::Reply& r : rs) {
    IdentifyMsg m;
    if (r.id == MSG_IDENTIFY && decode(r.payload.data(), (uint8_t)r.payload.size(), m)) {
      found = true;
      CHECK(m.protocol_version == PROTOCOL_VERSION && m.schema_hash == SCHEMA_HASH);
      CHECK(m.channels == cfg::CHANNELS && m.trajectory_points >= 64 && m.baud == 250000);
      CHECK(m.reset_cause == 1 && m.rx_buffer == cfg::UART_RX_SIZE && m.tx_buffer == cfg::UART_TX_SIZE);
    }
  }
  CHECK(found);  // unsolicited at boot
  host::Reply r{};
  CHECK(host::command(MSG_IDENTIFY_REQUEST, {}, &r) == Status::OK);
  CHECK(r.id == MSG_IDENTIFY && r.payload.size() == IDENTIFY_LEN);
  // Watchdog reset cause -> informational fault, not latched.
  sim::reset(false);
  sim::boot(1 << ResetCause::WATCHDOG);
  CHECK((safety::faults() & (1 << Fault::WATCHDOG_RESET)) && !safety::latched());
  sim::run(100);
  CHECK(all_safe());
}

TEST(link_watchdog) {
  all_active();
  sim::run(2000);  // no session: no watchdog
  CHECK(!safety::latched());
  CHECK(host::command(MSG_SESSION, {1}) == Status::OK);
  for (int i = 0; i < 10; ++i) {  // heartbeats every 300 ms keep it alive
    sim::run(300);
    CHECK(host::command(MSG_HEARTBEAT, {}) == Status::OK);
  }
  CHECK(!safety::latched());
  uint32_t t = 0;
  while (!safety::latched() && t < 2000) sim::step(), ++t;
  CHECK_MSG(t >= 495 && t <= 505, "tripped after %u ms", t);
  CHECK(safety::faults() & (1 << Fault::LINK_LOST));
  sim::run(2);
  CHECK(all_vent() && all_safe());
  note("link_trip_ms", t);
  CHECK(host::command(MSG_CLEAR_FAULTS, {}) == Status::OK);
  CHECK(!safety::latched() && all_vent());
}

TEST(overpressure_trip) {
  CHECK(host::set_setting(Setting::P_TRIP, 0, 150000.0f) == Status::OK);
  CHECK(host::set_setting(Setting::TRIP_TIME, 0xFF, 0.05f) == Status::OK);
  all_active();
  uint32_t above = 0, t = 0;
  while (!safety::latched() && t < 5000) {
    sim::step();
    ++t;
    if (sim::plant.p[0] > 150000) ++above;
  }
  CHECK(safety::faults() & (1 << Fault::OVERPRESSURE));
  CHECK(safety::channel_faults(0) & (1 << ChannelFault::OVERPRESSURE));
  CHECK_MSG(above >= 48 && above <= 56, "above=%u", above);  // trip_time plus the filter/sensor quantisation
  sim::run(2);
  CHECK(all_vent() && all_safe());
  note("overpressure_ms_above_trip", above);
  // Still above the trip level: clear refused; once vented, accepted.
  CHECK(host::command(MSG_CLEAR_FAULTS, {}) == Status::FAULT_LATCHED);
  sim::run(2000);
  CHECK(host::command(MSG_CLEAR_FAULTS, {}) == Status::OK);
  CHECK(safety::faults() == 0 && all_vent());
}

TEST(estop_input_latches) {
  all_active();
  sim::estop_pressed = true;
  sim::run(3);
  CHECK(safety::faults() & (1 << Fault::ESTOP_INPUT));
  sim::run(1);
  CHECK(all_safe() && all_vent());
  CHECK(host::command(MSG_CLEAR_FAULTS, {}) == Status::FAULT_LATCHED);  // still pressed
  sim::estop_pressed = false;
  sim::run(5);
  CHECK(safety::latched());  // released, but latched until cleared
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0, 5000})) == Status::FAULT_LATCHED);
  CHECK(host::command(MSG_CLEAR_FAULTS, {}) == Status::OK);
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0, 5000})) == Status::OK);
  // A one-tick glitch does not trip.
  sim::estop_pressed = true;
  sim::step();
  sim::estop_pressed = false;
  sim::run(5);
  CHECK(!safety::latched());
}

TEST(estop_command_latches) {
  all_active();
  CHECK(host::command(MSG_ESTOP, {}) == Status::OK);
  sim::run(2);
  CHECK(safety::faults() & (1 << Fault::ESTOP_COMMAND));
  CHECK(all_safe() && all_vent());
  CHECK(host::command(MSG_CLEAR_FAULTS, {}) == Status::OK);
  CHECK(all_vent() && !safety::latched());  // channels stay in VENT after the clear
}

TEST(sensor_fault_vents_channel) {
  all_active();
  sim::plant.sensor_override[1] = 0;  // open sensor
  sim::run(cfg::SENSOR_PERSIST + 2);
  CHECK(safety::channel_faults(1) & (1 << ChannelFault::SENSOR_LOW));
  CHECK(safety::faults() & (1 << Fault::SENSOR));
  CHECK(channel::mode(1) == Mode::VENT && !sim::out.valve[1]);
  CHECK(channel::mode(0) == Mode::DUTY);  // the others keep running
  CHECK(!safety::latched());
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{1, 5000})) == Status::FAULT_LATCHED);
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0, 5000})) == Status::OK);
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0xFF, 5000})) == Status::FAULT_LATCHED);
  sim::plant.sensor_override[2] = 1023;  // shorted sensor
  sim::run(cfg::SENSOR_PERSIST + 2);
  CHECK(safety::channel_faults(2) & (1 << ChannelFault::SENSOR_HIGH));
  CHECK(host::command(MSG_CLEAR_FAULTS, {}) == Status::FAULT_LATCHED);
  sim::plant.sensor_override[1] = -1;
  sim::plant.sensor_override[2] = -1;
  sim::run(5);
  CHECK(host::command(MSG_CLEAR_FAULTS, {}) == Status::OK);
  CHECK(safety::channel_faults(1) == 0 && channel::mode(1) == Mode::VENT);
}

TEST(setpoint_clip) {
  CHECK(host::command(MSG_SET_PRESSURE, payload(SetPressureMsg{0, 650000})) == Status::OK);
  sim::run(10);
  CHECK(channel::setpoint(0) == 550000.0f);
  CHECK(safety::channel_faults(0) & (1 << ChannelFault::SETPOINT_CLIPPED));
  CHECK(host::command(MSG_SET_PRESSURE, payload(SetPressureMsg{0, 100000})) == Status::OK);
  CHECK(!(safety::channel_faults(0) & (1 << ChannelFault::SETPOINT_CLIPPED)));
  CHECK(host::command(MSG_SET_PRESSURE, payload(SetPressureMsg{0, 5000000})) == Status::OUT_OF_RANGE);
  // Lowering p_max clips a running setpoint at once.
  CHECK(host::set_setting(Setting::P_MAX, 0, 80000.0f) == Status::OK);
  sim::run(10);
  CHECK(channel::setpoint(0) == 80000.0f);
}

// Everything a refused command could have changed, as text (with_outputs: also the controller outputs,
// which move by themselves while a channel is controlled).
static std::string snapshot(bool with_outputs = true) {
  std::string s;
  char b[64];
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    snprintf(b, sizeof b, "m%u d%u sp%.1f tr%u|", channel::mode(c), with_outputs ? channel::duty(c) : 0,
             channel::setpoint(c), trajectory::count(c));
    s += b;
  }
  for (uint8_t id = 0; id < SETTING_COUNT; ++id)
    for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
      snprintf(b, sizeof b, "%a,", settings::get(id, c));
      s += b;
    }
  snprintf(b, sizeof b, "f%u s%d t%u sv%d", safety::faults(), safety::session_open(), telemetry::rate(),
           settings::saving());
  s += b;
  for (uint8_t c = 0; c < cfg::CHANNELS && with_outputs; ++c) s += sim::out.valve[c] ? '1' : '0';
  return s;
}

TEST(latched_refusal_changes_nothing) {
  CHECK(host::command(MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{0, 0, 0, 0})) == Status::OK);
  CHECK(host::command(MSG_ESTOP, {}) == Status::OK);
  sim::run(5);
  std::string before = snapshot();
  uint16_t refused0 = link::counters.rx_refused;
  struct Cmd {
    uint8_t id;
    Bytes p;
  } cmds[] = {
      {MSG_SET_PRESSURE, payload(SetPressureMsg{0, 100000})},
      {MSG_SET_PRESSURE, payload(SetPressureMsg{0xFF, 100000})},
      {MSG_SET_DUTY, payload(SetDutyMsg{1, 5000})},
      {MSG_SET_BANGBANG, payload(SetBangbangMsg{2, 100000, 10000})},
      {MSG_SET_MODE, {0, Mode::PID}},
      {MSG_SET_MODE, {0xFF, Mode::DUTY}},
      {MSG_TRAJECTORY_CLEAR, {0}},
      {MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{0, 1, 100, 1000})},
      {MSG_TRAJECTORY_START, payload(TrajectoryStartMsg{1, 1})},
      {MSG_SET_SETTING, payload(SetSettingMsg{Setting::KP, 0, 0.5f})},
      {MSG_SAVE_SETTINGS, {}},
      {MSG_RESET_SETTINGS, {}},
  };
  for (const Cmd& c : cmds) CHECK_MSG(host::command(c.id, c.p) == Status::FAULT_LATCHED, "id=0x%02x", c.id);
  CHECK(link::counters.rx_refused == refused0 + sizeof(cmds) / sizeof(cmds[0]));
  sim::run(5);
  CHECK(snapshot() == before);
  // What must work while latched.
  host::Reply r{};
  CHECK(host::command(MSG_IDENTIFY_REQUEST, {}, &r) == Status::OK && r.id == MSG_IDENTIFY);
  CHECK(host::command(MSG_HEARTBEAT, {}) == Status::OK);
  CHECK(host::command(MSG_GET_STATUS, {}, &r) == Status::OK && r.id == MSG_STATUS);
  StatusMsg st{};
  CHECK(decode(r.payload.data(), (uint8_t)r.payload.size(), st, cfg::CHANNELS));
  CHECK(st.faults & (1 << Fault::ESTOP_COMMAND));
  CHECK(st.rx_refused == link::counters.rx_refused);
  CHECK(fabs(host::get_setting(Setting::KP, 0) - 2e-5f) < 1e-12f);
  CHECK(host::command(MSG_SET_TELEMETRY, payload(SetTelemetryMsg{10})) == Status::OK);
  CHECK(host::command(MSG_SESSION, {1}) == Status::OK);
  CHECK(host::command(MSG_SET_MODE, {0xFF, Mode::VENT}) == Status::OK);
  CHECK(host::command(MSG_ESTOP, {}) == Status::OK);
  CHECK(host::command(MSG_CLEAR_FAULTS, {}) == Status::OK);
  CHECK(!safety::latched());
}

TEST(out_of_range_refusal_changes_nothing) {
  CHECK(host::command(MSG_SET_PRESSURE, payload(SetPressureMsg{0, 100000})) == Status::OK);
  sim::run(10);
  std::string before = snapshot(false);
  CHECK(host::command(MSG_SET_MODE, {0, 9}) == Status::OUT_OF_RANGE);
  CHECK(host::command(MSG_SET_MODE, {7, Mode::VENT}) == Status::BAD_CHANNEL);
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{0, 20000})) == Status::OUT_OF_RANGE);
  CHECK(host::command(MSG_SET_BANGBANG, payload(SetBangbangMsg{0, 100000, -5})) == Status::OUT_OF_RANGE);
  CHECK(host::command(MSG_SET_TELEMETRY, payload(SetTelemetryMsg{1001})) == Status::OUT_OF_RANGE);
  CHECK(host::command(MSG_SESSION, {2}) == Status::OUT_OF_RANGE);
  CHECK(host::set_setting(Setting::KP, 0, 5.0f) == Status::OUT_OF_RANGE);
  CHECK(host::set_setting(Setting::KP, 0, 0.0f / 0.0f) == Status::OUT_OF_RANGE);
  CHECK(host::set_setting(Setting::KP, 0xFF, 2.0f) == Status::OUT_OF_RANGE);
  CHECK(host::set_setting(Setting::PWM_HZ, 0, 30.0f) == Status::BAD_CHANNEL);
  CHECK(host::set_setting(99, 0xFF, 1.0f) == Status::BAD_SETTING);
  CHECK(host::command(MSG_SET_MODE, {0, Mode::TRAJECTORY}) == Status::TRAJECTORY_INVALID);
  sim::run(10);
  // The PID setpoint and mode are unchanged (pressure itself moves, so compare the command state only).
  CHECK(channel::mode(0) == Mode::PID && channel::setpoint(0) == 100000.0f);
  CHECK(snapshot(false) == before);
}
