// The test's side of the serial link: an independent reference COBS/CRC implementation, frame building,
// and reading the device's replies back from the simulated wire.
#pragma once
#include <stdint.h>

#include <vector>

#include "generated/protocol.h"

namespace host {

typedef std::vector<uint8_t> Bytes;

// Reference CRC-16/CCITT-FALSE (table-free, written independently of core/crc16.cpp).
uint16_t ref_crc(const Bytes& data);
// Reference COBS encoder.
Bytes ref_cobs_encode(const Bytes& in);
// Reference COBS decoder; false when malformed.
bool ref_cobs_decode(const Bytes& in, Bytes& out);
// A complete wire frame: COBS([seq][id][payload][crc LE]) + 0x00.
Bytes frame(uint8_t seq, uint8_t id, const Bytes& payload);

struct Reply {
  uint8_t seq, id;
  Bytes payload;
};

// Parses every complete frame in sim::tx_wire (and removes them); frames that fail the reference checks
// are counted in *bad.
std::vector<Reply> take_replies(int* bad = nullptr);

// Queues a command for the device (next seq).
uint8_t send(uint8_t id, const Bytes& payload);
// Sends a command, runs ticks until its ACK arrives (or max_ticks) and returns the status (0xEE = no ACK).
// The data reply, if any, goes to *data.
uint8_t command(uint8_t id, const Bytes& payload, Reply* data = nullptr, uint32_t max_ticks = 50);
// Typed encoders: one per message the tests send.
template <typename M>
Bytes payload(const M& m) {
  uint8_t buf[proto::MAX_PAYLOAD];
  uint8_t n = proto::encode(m, buf);
  return Bytes(buf, buf + n);
}
// SET_SETTING / GET_SETTING helpers.
uint8_t set_setting(uint8_t id, uint8_t ch, float v);
float get_setting(uint8_t id, uint8_t ch);
// Latest telemetry seen (decoded), false when none.
bool last_telemetry(const std::vector<Reply>& rs, proto::TelemetryMsg& t);

}  // namespace host
