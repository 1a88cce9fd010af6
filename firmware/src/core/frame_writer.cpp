#include "frame_writer.h"

#include "crc16.h"
#include "generated/protocol.h"
#include "link_counters.h"
#include "platform.h"

namespace link {

static uint8_t tx_seq;

// Restarts the outgoing sequence number.
void writer_reset() { tx_seq = 0; }

// Queues one frame whole or drops it (counted).
bool send(uint8_t id, const uint8_t* payload, uint8_t n) {
  if (n > proto::MAX_PAYLOAD) {
    bump(counters.tx_dropped);
    return false;
  }
  uint8_t raw[proto::MAX_PAYLOAD + 4];
  uint8_t out[wire_size(proto::MAX_PAYLOAD)];
  raw[0] = tx_seq++;  // counts attempts, so a dropped frame leaves a visible gap
  raw[1] = id;
  for (uint8_t i = 0; i < n; ++i) raw[2 + i] = payload[i];
  uint16_t crc = crc16::compute(raw, (uint16_t)(n + 2));
  raw[n + 2] = (uint8_t)crc;
  raw[n + 3] = (uint8_t)(crc >> 8);
  uint8_t len = cobs::encode(raw, (uint8_t)(n + 4), out);
  out[len++] = 0;
  if (!platform::uart_write(out, len)) {
    bump(counters.tx_dropped);
    return false;
  }
  return true;
}

}  // namespace link
