// Sends frames: [seq][id][payload][crc16 LE], COBS-encoded and 0x00-terminated, never blocking.
#pragma once
#include <stdint.h>

#include "cobs.h"
#include "generated/protocol.h"

namespace link {

// Bytes a frame with a payload of n bytes takes on the wire (encoded + delimiter).
constexpr uint8_t wire_size(uint8_t n) { return (uint8_t)(cobs::encoded_size((uint8_t)(n + 4)) + 1); }

// UART queue space kept free for command replies (the largest data reply plus its ACK).
constexpr uint8_t REPLY_RESERVE = (uint8_t)(wire_size(proto::STATUS_LEN + proto::MAX_CHANNELS * proto::STATUS_CHANNEL_LEN) +
                                            wire_size(proto::ACK_LEN));

// Restarts the outgoing sequence number.
void writer_reset();
// Queues one frame whole; when the UART queue has no room it is dropped, counted in tx_dropped, and false returned.
bool send(uint8_t id, const uint8_t* payload, uint8_t n);

}  // namespace link
