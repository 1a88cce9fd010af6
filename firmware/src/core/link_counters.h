// Counters of the serial link: every received frame and every way a frame can be rejected or dropped.
#pragma once
#include <stdint.h>

namespace link {

struct Counters {
  uint32_t rx_frames;         // frames that passed COBS, length and CRC checks
  uint16_t rx_crc_errors;     // CRC mismatch
  uint16_t rx_cobs_errors;    // malformed COBS
  uint16_t rx_length_errors;  // too short to hold seq+id+crc, or payload length wrong for the message
  uint16_t rx_unknown;        // verified frame with an id the firmware does not accept
  uint16_t rx_refused;        // verified, known command answered with a nack (range, channel, latched, ...)
  uint16_t rx_overflows;      // frame longer than the receive buffer (discarded up to the next delimiter)
  uint16_t tx_dropped;        // outgoing frames dropped because the UART queue had no room
};

extern Counters counters;

// Zeroes every counter.
void reset();
// Saturating increment for 16-bit counters.
inline void bump(uint16_t& c) { if (c != 0xFFFF) ++c; }
// Sum of the receive error counters plus UART overflows (telemetry `rx_errors`, wraps).
uint16_t rx_errors();

}  // namespace link
