// Telemetry rate, content, size on the wire, and non-blocking drops.
#include <math.h>

#include "check.h"
#include "config.h"
#include "frame_writer.h"
#include "generated/protocol.h"
#include "host_link.h"
#include "link_counters.h"
#include "telemetry.h"
#include "test_platform.h"

using namespace proto;
using host::payload;

TEST(telemetry_rate_and_content) {
  CHECK(host::command(MSG_SET_DUTY, payload(SetDutyMsg{1, 4000})) == Status::OK);
  CHECK(host::command(MSG_SET_TELEMETRY, payload(SetTelemetryMsg{100})) == Status::OK);
  host::take_replies();
  sim::run(1000);
  int frames = 0;
  uint16_t first = 0, last = 0;
  TelemetryMsg t{};
  for (const host::Reply& r : host::take_replies()) {
    if (r.id != MSG_TELEMETRY) continue;
    CHECK(decode(r.payload.data(), (uint8_t)r.payload.size(), t, cfg::CHANNELS));
    if (frames == 0) first = t.counter;
    last = t.counter;
    ++frames;
  }
  CHECK_MSG(frames >= 99 && frames <= 101, "frames=%d", frames);
  CHECK(last - first == frames - 1);  // no gaps
  CHECK((t.ch[1].mode_fault >> 5) == Mode::DUTY && t.ch[1].duty == 4000);
  CHECK(fabs(t.ch[1].pressure * 32.0 - sim::plant.p[1]) < 20000);
  CHECK(t.flags & (1 << Flag::PUMP_ON));
  CHECK(t.time > 0);
}

TEST(telemetry_wire_size) {
  uint8_t n = telemetry::payload_size();
  CHECK(n == TELEMETRY_LEN + cfg::CHANNELS * TELEMETRY_CHANNEL_LEN);
  note("payload_B", n);
  note("wire_B", link::wire_size(n));
  note("max_frames_per_s_250k", 25000.0 / link::wire_size(n));
  if (cfg::CHANNELS == 4) CHECK(link::wire_size(n) == 47);
}

TEST(telemetry_never_blocks) {
  sim::tx_bytes_per_tick = 10;  // a slow line: 100 kBd
  CHECK(host::command(MSG_SET_TELEMETRY, payload(SetTelemetryMsg{1000}), nullptr, 500) == Status::OK);
  host::take_replies();
  uint16_t dropped0 = link::counters.tx_dropped;
  sim::run(1000);
  int frames = 0;
  for (const host::Reply& r : host::take_replies()) frames += r.id == MSG_TELEMETRY;
  uint16_t dropped = (uint16_t)(link::counters.tx_dropped - dropped0);
  CHECK(dropped > 500);
  CHECK(frames + dropped >= 995 && frames + dropped <= 1001);
  // Commands are still answered while telemetry saturates the line.
  CHECK(host::command(MSG_HEARTBEAT, {}, nullptr, 100) == Status::OK);
  note("frames", frames);
  note("dropped", dropped);
}

TEST(telemetry_lossless_500hz) {
  CHECK(host::command(MSG_SET_TELEMETRY, payload(SetTelemetryMsg{500})) == Status::OK);
  host::take_replies();
  uint16_t dropped0 = link::counters.tx_dropped;
  sim::run(2000);
  int frames = 0;
  for (const host::Reply& r : host::take_replies()) frames += r.id == MSG_TELEMETRY;
  CHECK(link::counters.tx_dropped == dropped0);
  CHECK_MSG(frames >= 990, "frames=%d", frames);
}
