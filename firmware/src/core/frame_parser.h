// Turns the received byte stream into verified frames: COBS-decoded, length-checked, CRC-checked.
// Every rejected frame is counted in link::counters; the parser resynchronises at the next 0x00.
#pragma once
#include <stdint.h>

#include "cobs.h"
#include "generated/protocol.h"

namespace link {

// A verified frame: valid to act on until the next feed().
struct Frame {
  uint8_t seq;
  uint8_t id;
  uint8_t len;             // payload length
  const uint8_t* payload;
};

// Longest payload the firmware receives. Host->device commands are short (the longest, TRAJECTORY_POINT, has
// 10 bytes; commands.cpp asserts every command fits), so the receive buffer is not sized for MAX_PAYLOAD:
// a longer frame -- never a valid command -- is counted as an overflow. Saves 48 B of the 2 KB RAM budget.
constexpr uint8_t RX_MAX_PAYLOAD = 16;

class FrameParser {
 public:
  // Largest decoded frame: seq + id + payload + crc.
  static constexpr uint8_t MAX_DECODED = 2 + RX_MAX_PAYLOAD + 2;
  // Largest encoded frame (without the delimiter).
  static constexpr uint8_t MAX_ENCODED = cobs::encoded_size(MAX_DECODED);

  // Forgets any partial frame.
  void reset();
  // Takes one byte; returns true when it completed a verified frame (then read frame()).
  bool feed(uint8_t byte);
  // The last verified frame.
  const Frame& frame() const { return frame_; }

 private:
  // Decodes and verifies the buffered block; true when it is a good frame.
  bool finish();

  uint8_t buf_[MAX_ENCODED];
  uint8_t n_;
  bool overflowed_;
  Frame frame_;
};

}  // namespace link
