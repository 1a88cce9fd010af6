#include "commands.h"

#include "app_internal.h"
#include "channel.h"
#include "systick.h"
#include "config.h"
#include "crc16.h"
#include "frame_writer.h"
#include "generated/protocol.h"
#include "link_counters.h"
#include "platform.h"
#include "safety.h"
#include "settings.h"
#include "telemetry.h"
#include "trajectory.h"

namespace commands {

using namespace proto;
using proto::Status::OK;

typedef uint8_t (*Handler)(const link::Frame& f);

// Handlers check everything first and only then change state, so a refused command changes nothing.
// The dispatcher checked the payload length already; decode() failing again is answered BAD_LENGTH.

// True when ch addresses one channel, or all when allow_all and ch == CHANNEL_ALL.
static bool valid_channel(uint8_t ch, bool allow_all) {
  return ch < cfg::CHANNELS || (allow_all && ch == CHANNEL_ALL);
}
// First channel addressed by ch (CHANNEL_ALL = every channel).
static uint8_t first(uint8_t ch) { return ch == CHANNEL_ALL ? 0 : ch; }
// One past the last channel addressed by ch.
static uint8_t last(uint8_t ch) { return ch == CHANNEL_ALL ? cfg::CHANNELS : (uint8_t)(ch + 1); }

// Status for a channel command that would leave VENT on the addressed channels.
static uint8_t check_active(uint8_t ch) {
  if (!valid_channel(ch, true)) return Status::BAD_CHANNEL;
  if (safety::latched()) return Status::FAULT_LATCHED;
  for (uint8_t c = first(ch); c < last(ch); ++c)
    if (safety::channel_blocked(c)) return Status::FAULT_LATCHED;
  return OK;
}

// Accepted setpoints (Pa) before clipping to [0, p_max]: physically plausible gauge pressures.
static bool plausible_pressure(int32_t pa) { return pa >= -101325L && pa <= 1000000L; }

// IDENTIFY_REQUEST: answers IDENTIFY.
static uint8_t on_identify_request(const link::Frame&) {
  send_identify();
  return OK;
}

// HEARTBEAT: nothing beyond feeding the link watchdog (done for every verified frame).
static uint8_t on_heartbeat(const link::Frame&) { return OK; }

// SESSION: opens or closes the host session.
static uint8_t on_session(const link::Frame& f) {
  SessionMsg m{};
  if (!decode(f.payload, f.len, m)) return Status::BAD_LENGTH;
  if (m.open > 1) return Status::OUT_OF_RANGE;
  safety::set_session(m.open == 1, systick::ticks());
  return OK;
}

// SET_MODE: switches the mode of one or all channels (VENT is allowed in any state).
static uint8_t on_set_mode(const link::Frame& f) {
  SetModeMsg m{};
  if (!decode(f.payload, f.len, m)) return Status::BAD_LENGTH;
  if (!valid_channel(m.channel, true)) return Status::BAD_CHANNEL;
  if (m.mode >= channel::mode_count()) return Status::OUT_OF_RANGE;
  if (m.mode != Mode::VENT) {
    uint8_t st = check_active(m.channel);
    if (st != OK) return st;
    for (uint8_t c = first(m.channel); c < last(m.channel); ++c) {
      st = channel::selectable(c, m.mode);
      if (st != OK) return st;
    }
  }
  for (uint8_t c = first(m.channel); c < last(m.channel); ++c) channel::select(c, m.mode);
  return OK;
}

// SET_PRESSURE: PID to a setpoint (clipped to p_max).
static uint8_t on_set_pressure(const link::Frame& f) {
  SetPressureMsg m{};
  if (!decode(f.payload, f.len, m)) return Status::BAD_LENGTH;
  uint8_t st = check_active(m.channel);
  if (st != OK) return st;
  if (!plausible_pressure(m.pressure)) return Status::OUT_OF_RANGE;
  for (uint8_t c = first(m.channel); c < last(m.channel); ++c) channel::set_pressure(c, (float)m.pressure);
  return OK;
}

// SET_DUTY: open-loop valve duty.
static uint8_t on_set_duty(const link::Frame& f) {
  SetDutyMsg m{};
  if (!decode(f.payload, f.len, m)) return Status::BAD_LENGTH;
  uint8_t st = check_active(m.channel);
  if (st != OK) return st;
  if (m.duty > 10000) return Status::OUT_OF_RANGE;
  for (uint8_t c = first(m.channel); c < last(m.channel); ++c) channel::set_duty(c, m.duty);
  return OK;
}

// SET_BANGBANG: hysteresis control around a setpoint.
static uint8_t on_set_bangbang(const link::Frame& f) {
  SetBangbangMsg m{};
  if (!decode(f.payload, f.len, m)) return Status::BAD_LENGTH;
  uint8_t st = check_active(m.channel);
  if (st != OK) return st;
  SettingInfo band;
  setting_info(Setting::BAND, band);
  if (!plausible_pressure(m.setpoint) || m.band < 0 || (float)m.band > band.max) return Status::OUT_OF_RANGE;
  for (uint8_t c = first(m.channel); c < last(m.channel); ++c)
    channel::set_bangbang(c, (float)m.setpoint, (float)m.band);
  return OK;
}

// True while channel c plays a trajectory that has not finished.
static bool playing(uint8_t c) {
  return channel::playing(c);
}

// TRAJECTORY_CLEAR: forgets the points of one or all channels.
static uint8_t on_trajectory_clear(const link::Frame& f) {
  TrajectoryClearMsg m{};
  if (!decode(f.payload, f.len, m)) return Status::BAD_LENGTH;
  if (!valid_channel(m.channel, true)) return Status::BAD_CHANNEL;
  for (uint8_t c = first(m.channel); c < last(m.channel); ++c)
    if (playing(c)) return Status::BUSY;
  for (uint8_t c = first(m.channel); c < last(m.channel); ++c) trajectory::clear(c);
  return OK;
}

// TRAJECTORY_POINT: appends one profile point.
static uint8_t on_trajectory_point(const link::Frame& f) {
  TrajectoryPointMsg m{};
  if (!decode(f.payload, f.len, m)) return Status::BAD_LENGTH;
  if (!valid_channel(m.channel, false)) return Status::BAD_CHANNEL;
  if (playing(m.channel)) return Status::BUSY;
  return trajectory::set_point(m.channel, m.index, m.time, m.pressure);
}

// TRAJECTORY_START: starts the profiles of the masked channels on the same tick.
static uint8_t on_trajectory_start(const link::Frame& f) {
  TrajectoryStartMsg m{};
  if (!decode(f.payload, f.len, m)) return Status::BAD_LENGTH;
  if (m.mask == 0 || (cfg::CHANNELS < 8 && (m.mask >> cfg::CHANNELS) != 0)) return Status::BAD_CHANNEL;
  if (safety::latched()) return Status::FAULT_LATCHED;
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    if (!(m.mask & (1 << c))) continue;
    if (safety::channel_blocked(c)) return Status::FAULT_LATCHED;
    if (!trajectory::startable(c)) return Status::TRAJECTORY_INVALID;
  }
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c)  // same poll, so they start on the same tick
    if (m.mask & (1 << c)) channel::start_trajectory(c, m.loops);
  return OK;
}

// ESTOP: latches the e-stop.
static uint8_t on_estop(const link::Frame&) {
  safety::trip(Fault::ESTOP_COMMAND);
  return OK;
}

// CLEAR_FAULTS: releases the faults whose cause is gone (all or nothing).
static uint8_t on_clear_faults(const link::Frame&) { return safety::clear(); }

// SET_TELEMETRY: telemetry rate.
static uint8_t on_set_telemetry(const link::Frame& f) {
  SetTelemetryMsg m{};
  if (!decode(f.payload, f.len, m)) return Status::BAD_LENGTH;
  if (m.rate > telemetry::MAX_RATE) return Status::OUT_OF_RANGE;
  telemetry::set_rate(m.rate);
  return OK;
}

// GET_SETTING: answers SETTING.
static uint8_t on_get_setting(const link::Frame& f) {
  GetSettingMsg m{};
  if (!decode(f.payload, f.len, m)) return Status::BAD_LENGTH;
  uint8_t st = settings::check_address(m.setting, m.channel, false);
  if (st != OK) return st;
  SettingMsg r{};
  r.setting = m.setting;
  r.channel = m.channel;
  r.value = settings::get(m.setting, m.channel == CHANNEL_ALL ? 0 : m.channel);
  uint8_t out[SETTING_LEN];
  link::send(MSG_SETTING, out, encode(r, out));
  return OK;
}

// SET_SETTING: range-checked write into RAM.
static uint8_t on_set_setting(const link::Frame& f) {
  SetSettingMsg m{};
  if (!decode(f.payload, f.len, m)) return Status::BAD_LENGTH;
  uint8_t st = settings::set(m.setting, m.channel, m.value);
  if (st == OK) app::configure_all();
  return st;
}

// SAVE_SETTINGS: starts the EEPROM write; the ACK follows when it is done and verified.
static uint8_t on_save_settings(const link::Frame&) {
  uint8_t st = settings::save_begin();
  if (st != OK) return st;
  return DEFERRED;
}

// RESET_SETTINGS: defaults into RAM.
static uint8_t on_reset_settings(const link::Frame&) {
  if (settings::saving()) return Status::BUSY;
  settings::load_defaults();
  app::configure_all();
  return OK;
}

// GET_STATUS: answers STATUS.
static uint8_t on_get_status(const link::Frame&) {
  StatusMsg s{};
  const link::Counters& k = link::counters;
  s.faults = safety::faults();
  s.rx_frames = k.rx_frames;
  s.rx_crc_errors = k.rx_crc_errors;
  s.rx_cobs_errors = k.rx_cobs_errors;
  s.rx_length_errors = k.rx_length_errors;
  s.rx_unknown = k.rx_unknown;
  s.rx_refused = k.rx_refused;
  uint32_t ovf = (uint32_t)k.rx_overflows + platform::uart_rx_overflows();
  s.rx_overflows = ovf > 0xFFFF ? 0xFFFF : (uint16_t)ovf;
  s.tx_dropped = k.tx_dropped;
  s.uptime = systick::ticks();
  s.tick_max = app::tick_max();
  s.reset_cause = app::reset_cause();
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) s.ch[c].fault = safety::channel_faults(c);
  uint8_t out[STATUS_LEN + MAX_CHANNELS * STATUS_CHANNEL_LEN];
  link::send(MSG_STATUS, out, encode(s, out, cfg::CHANNELS));
  return OK;
}

// Sends IDENTIFY.
void send_identify() {
  IdentifyMsg m{};
  m.protocol_version = PROTOCOL_VERSION;
  m.fw_major = cfg::FW_MAJOR;
  m.fw_minor = cfg::FW_MINOR;
  m.fw_patch = cfg::FW_PATCH;
  m.git_hash = cfg::GIT_HASH;
  m.schema_hash = SCHEMA_HASH;
  m.channels = cfg::CHANNELS;
  m.rx_buffer = cfg::UART_RX_SIZE;
  m.tx_buffer = cfg::UART_TX_SIZE;
  m.trajectory_points = trajectory::POINTS;
  m.reset_cause = app::reset_cause();
  m.baud = cfg::BAUD;
  m.settings_generation = settings::image_generation();
  uint8_t out[IDENTIFY_LEN];
  link::send(MSG_IDENTIFY, out, encode(m, out));
}

// Every command must fit the receive buffer: the largest of the lengths (one argument: itself).
static constexpr uint8_t longest(uint8_t a) { return a; }
template <typename... T>
// The largest of its arguments.
static constexpr uint8_t longest(uint8_t a, T... rest) { return a > longest(rest...) ? a : longest(rest...); }
static_assert(longest(IDENTIFY_REQUEST_LEN, HEARTBEAT_LEN, SESSION_LEN, SET_MODE_LEN, SET_PRESSURE_LEN, SET_DUTY_LEN,
                      SET_BANGBANG_LEN, TRAJECTORY_CLEAR_LEN, TRAJECTORY_POINT_LEN, TRAJECTORY_START_LEN, ESTOP_LEN,
                      CLEAR_FAULTS_LEN, SET_TELEMETRY_LEN, GET_SETTING_LEN, SET_SETTING_LEN, SAVE_SETTINGS_LEN,
                      RESET_SETTINGS_LEN, GET_STATUS_LEN) <= link::RX_MAX_PAYLOAD,
              "a command is longer than the receive buffer");

// One row of the command table.
struct Entry {
  uint8_t id;
  uint8_t len;
  uint8_t flags;   // ALWAYS: allowed while a fault is latched (the handler may still refuse); QUERY: answered
                   // with data, so a retransmission is simply answered again
  Handler fn;
};

constexpr uint8_t ALWAYS = 1, QUERY = 2;

// Every host->device message, in schema order.
static const Entry TABLE[] SG_FLASH = {
    {MSG_IDENTIFY_REQUEST, IDENTIFY_REQUEST_LEN, ALWAYS | QUERY, on_identify_request},
    {MSG_HEARTBEAT, HEARTBEAT_LEN, ALWAYS, on_heartbeat},
    {MSG_SESSION, SESSION_LEN, ALWAYS, on_session},
    {MSG_SET_MODE, SET_MODE_LEN, ALWAYS, on_set_mode},
    {MSG_SET_PRESSURE, SET_PRESSURE_LEN, 0, on_set_pressure},
    {MSG_SET_DUTY, SET_DUTY_LEN, 0, on_set_duty},
    {MSG_SET_BANGBANG, SET_BANGBANG_LEN, 0, on_set_bangbang},
    {MSG_TRAJECTORY_CLEAR, TRAJECTORY_CLEAR_LEN, 0, on_trajectory_clear},
    {MSG_TRAJECTORY_POINT, TRAJECTORY_POINT_LEN, 0, on_trajectory_point},
    {MSG_TRAJECTORY_START, TRAJECTORY_START_LEN, 0, on_trajectory_start},
    {MSG_ESTOP, ESTOP_LEN, ALWAYS, on_estop},
    {MSG_CLEAR_FAULTS, CLEAR_FAULTS_LEN, ALWAYS, on_clear_faults},
    {MSG_SET_TELEMETRY, SET_TELEMETRY_LEN, ALWAYS, on_set_telemetry},
    {MSG_GET_SETTING, GET_SETTING_LEN, ALWAYS | QUERY, on_get_setting},
    {MSG_SET_SETTING, SET_SETTING_LEN, 0, on_set_setting},
    {MSG_SAVE_SETTINGS, SAVE_SETTINGS_LEN, 0, on_save_settings},
    {MSG_RESET_SETTINGS, RESET_SETTINGS_LEN, 0, on_reset_settings},
    {MSG_GET_STATUS, GET_STATUS_LEN, ALWAYS | QUERY, on_get_status},
};

// Sends the ACK of a command.
void send_ack(uint8_t seq, uint8_t id, uint8_t status) {
  AckMsg a{};
  a.ack_seq = seq;
  a.ack_id = id;
  a.status = status;
  uint8_t out[ACK_LEN];
  link::send(MSG_ACK, out, encode(a, out));
}

// The last command acted on, so that a retransmission (same seq, id and payload, the host's retry of a command
// whose ACK it missed or is still waiting for) is answered with the same ACK instead of running it again.
struct Last {
  uint16_t tick;      // when it (or its latest retransmission) arrived (low 16 bits of the tick count)
  uint16_t crc;       // CRC-16 of its payload
  uint8_t seq, id;
  uint8_t status;     // the ACK it got
  bool valid;
  bool pending;       // its ACK is deferred (SAVE_SETTINGS still writing)
};
static Last prev;
constexpr uint32_t RETRY_WINDOW = 2000;  // ticks: later, an identical frame is a new command

// Forgets the last command (boot).
void reset() { prev.valid = prev.pending = false; }

// True when f repeats the last command within the retry window (then it is answered, not run again).
static bool retransmission(const link::Frame& f, uint16_t crc, uint32_t now) {
  if (!prev.valid || f.seq != prev.seq || f.id != prev.id || crc != prev.crc) return false;
  if ((uint16_t)((uint16_t)now - prev.tick) > RETRY_WINDOW) return false;
  prev.tick = (uint16_t)now;
  return true;
}

// The deferred command (SAVE_SETTINGS) finished with status st: sends its ACK.
void deferred_done(uint8_t st) {
  if (!prev.pending) return;
  prev.pending = false;
  prev.status = st;
  if (st != OK) link::bump(link::counters.rx_refused);
  send_ack(prev.seq, prev.id, st);
}

// Acts on one verified frame and answers it.
void dispatch(const link::Frame& f) {
  uint32_t now = systick::ticks();
  safety::feed_link(now);
  Entry e{};
  bool found = false;
  for (uint8_t i = 0; i < sizeof(TABLE) / sizeof(TABLE[0]); ++i) {
    sg_flash_read(&e, &TABLE[i], sizeof(Entry));
    if (e.id == f.id) {
      found = true;
      break;
    }
  }
  uint16_t crc = crc16::compute(f.payload, f.len);
  if (found && !(e.flags & QUERY) && retransmission(f, crc, now)) {
    if (!prev.pending) send_ack(f.seq, f.id, prev.status);  // a deferred ACK answers every copy when it is sent
    return;
  }
  uint8_t status;
  if (!found) {
    status = Status::UNKNOWN_MESSAGE;
    link::bump(link::counters.rx_unknown);
  } else if (f.len != e.len) {
    status = Status::BAD_LENGTH;
    link::bump(link::counters.rx_length_errors);
  } else if (!(e.flags & ALWAYS) && safety::latched()) {
    status = Status::FAULT_LATCHED;
  } else {
    status = e.fn(f);
  }
  prev.valid = found && !(e.flags & QUERY);
  prev.seq = f.seq;
  prev.id = f.id;
  prev.crc = crc;
  prev.tick = (uint16_t)now;
  prev.pending = status == DEFERRED;
  prev.status = status;
  if (status == DEFERRED) return;
  if (status != OK && status != Status::UNKNOWN_MESSAGE && status != Status::BAD_LENGTH)
    link::bump(link::counters.rx_refused);
  send_ack(f.seq, f.id, status);
}

}  // namespace commands
