// Retransmissions: the host retries a command whose ACK is late with the same seq and id. An immediate repeat of
// the last command (same seq, id and payload) is answered with the original ACK and not run again.
#include <math.h>

#include "channel.h"
#include "check.h"
#include "generated/protocol.h"
#include "host_link.h"
#include "link_counters.h"
#include "settings.h"
#include "test_platform.h"
#include "trajectory.h"

using namespace proto;
using host::Bytes;
using host::payload;

// Queues one frame with an explicit seq (as a retrying host sends it).
static void send_raw(uint8_t seq, uint8_t id, const Bytes& p) {
  Bytes f = host::frame(seq, id, p);
  sim::rx_queue.insert(sim::rx_queue.end(), f.begin(), f.end());
}

// ACK statuses for (seq, id) seen over n ticks.
static std::vector<uint8_t> acks_over(uint32_t n, uint8_t seq, uint8_t id) {
  std::vector<uint8_t> out;
  for (uint32_t t = 0; t < n; ++t) {
    sim::step();
    for (const host::Reply& r : host::take_replies())
      if (r.id == MSG_ACK && r.payload.size() == 3 && r.payload[0] == seq && r.payload[1] == id) out.push_back(r.payload[2]);
  }
  return out;
}

TEST(retransmitted_start_is_not_run_twice) {
  for (uint8_t i = 0; i < 2; ++i)  // 0 ms: 0 Pa, 1000 ms: 100 kPa
    CHECK(host::command(MSG_TRAJECTORY_POINT, payload(TrajectoryPointMsg{0, i, 1000u * i, 100000 * i})) == Status::OK);
  Bytes start = payload(TrajectoryStartMsg{0x01, 1});
  send_raw(200, MSG_TRAJECTORY_START, start);
  CHECK(acks_over(300, 200, MSG_TRAJECTORY_START) == std::vector<uint8_t>{Status::OK});
  float sp = channel::setpoint(0);
  // 299 ms into the 0 -> 100 kPa ramp (started in the first poll), as sampled at the channel's last control update
  // (every cfg::CONTROL_TICKS ms: up to 3 ms = 300 Pa earlier).
  CHECK_MSG(sp > 29550.0f && sp < 29950.0f, "sp=%f", sp);
  uint32_t frames = link::counters.rx_frames;
  send_raw(200, MSG_TRAJECTORY_START, start);  // the host's retry: answered again, not restarted
  CHECK(acks_over(100, 200, MSG_TRAJECTORY_START) == std::vector<uint8_t>{Status::OK});
  CHECK(link::counters.rx_frames == frames + 1);
  CHECK_MSG(channel::setpoint(0) > 39550.0f && channel::setpoint(0) < 39950.0f, "sp=%f", channel::setpoint(0));
  // The same command with a new seq is a new command: it restarts the profile.
  send_raw(201, MSG_TRAJECTORY_START, start);
  CHECK(acks_over(10, 201, MSG_TRAJECTORY_START) == std::vector<uint8_t>{Status::OK});
  CHECK_MSG(channel::setpoint(0) > 550.0f && channel::setpoint(0) < 950.0f, "sp=%f", channel::setpoint(0));
  // A changed payload under the same seq is not a retransmission either.
  send_raw(201, MSG_TRAJECTORY_START, payload(TrajectoryStartMsg{0x01, 2}));
  CHECK(acks_over(5, 201, MSG_TRAJECTORY_START) == std::vector<uint8_t>{Status::OK});
}

TEST(retransmitted_save_is_acked_once_and_not_saved_again) {
  CHECK(host::set_setting(Setting::KP, 0, 3e-5f) == Status::OK);
  send_raw(77, MSG_SAVE_SETTINGS, {});
  CHECK(acks_over(20, 77, MSG_SAVE_SETTINGS).empty());  // still writing: the ACK is deferred
  send_raw(77, MSG_SAVE_SETTINGS, {});                   // retry while saving: no BUSY, no second save
  std::vector<uint8_t> a = acks_over(3000, 77, MSG_SAVE_SETTINGS);
  CHECK_MSG(a == std::vector<uint8_t>{Status::OK}, "acks=%zu", a.size());
  CHECK(!settings::saving());
  uint32_t writes = sim::eeprom_writes;
  send_raw(77, MSG_SAVE_SETTINGS, {});  // retry after the ACK was lost: the same ACK again
  CHECK(acks_over(20, 77, MSG_SAVE_SETTINGS) == std::vector<uint8_t>{Status::OK});
  CHECK(sim::eeprom_writes == writes && !settings::saving());
}

TEST(retransmitted_refusal_and_queries) {
  // A refused command's retry gets the same refusal (and is counted once).
  uint16_t refused = link::counters.rx_refused;
  send_raw(9, MSG_SET_DUTY, payload(SetDutyMsg{0, 20000}));
  send_raw(9, MSG_SET_DUTY, payload(SetDutyMsg{0, 20000}));
  CHECK((acks_over(10, 9, MSG_SET_DUTY) == std::vector<uint8_t>{Status::OUT_OF_RANGE, Status::OUT_OF_RANGE}));
  CHECK(link::counters.rx_refused == refused + 1);
  // Queries are answered in full every time (their data reply is what the host waits for).
  send_raw(10, MSG_GET_STATUS, {});
  send_raw(10, MSG_GET_STATUS, {});
  int status_replies = 0;
  for (int t = 0; t < 10; ++t) {
    sim::step();
    for (const host::Reply& r : host::take_replies()) status_replies += r.id == MSG_STATUS;
  }
  CHECK(status_replies == 2);
  // After the retry window an identical frame is a new command.
  send_raw(11, MSG_SET_DUTY, payload(SetDutyMsg{0, 3000}));
  CHECK(acks_over(5, 11, MSG_SET_DUTY) == std::vector<uint8_t>{Status::OK});
  CHECK(host::command(MSG_SET_MODE, {0, Mode::VENT}) == Status::OK);
  sim::run(2100);
  send_raw(11, MSG_SET_DUTY, payload(SetDutyMsg{0, 3000}));
  CHECK(acks_over(5, 11, MSG_SET_DUTY) == std::vector<uint8_t>{Status::OK});
  CHECK(channel::mode(0) == Mode::DUTY);
}
