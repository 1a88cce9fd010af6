#include "frame_writer.h"

#include "crc16.h"
#include "generated/protocol.h"
#include "link_counters.h"
#include "platform.h"

namespace link {

static uint8_t tx_seq;

// Restarts the outgoing sequence number.
void writer_reset() { tx_seq = 0; }

// Queues one frame whole or drops it (counted). One pass over the bytes: each goes through the CRC and the COBS
// encoder as it is read, straight from the payload.
bool send(uint8_t id, const uint8_t* payload, uint8_t n) {
  if (n > proto::MAX_PAYLOAD) {
    bump(counters.tx_dropped);
    return false;
  }
  uint8_t out[wire_size(proto::MAX_PAYLOAD)];
  cobs::Encoder e(out);
  uint8_t seq = tx_seq++;  // counts attempts, so a dropped frame leaves a visible gap
  crc16::Running crc;
  crc.put(seq);
  e.put(seq);
  crc.put(id);
  e.put(id);
  for (const uint8_t* p = payload; p != payload + n; ++p) {
    uint8_t b = *p;
    crc.put(b);
    e.put(b);
  }
  e.put(crc.lo);
  e.put(crc.hi);
  uint8_t len = e.finish();
  out[len++] = 0;
  if (!platform::uart_write(out, len)) {
    bump(counters.tx_dropped);
    return false;
  }
  return true;
}

}  // namespace link
