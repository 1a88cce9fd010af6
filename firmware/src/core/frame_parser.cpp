#include "frame_parser.h"

#include "crc16.h"
#include "link_counters.h"

namespace link {

// Forgets any partial frame.
void FrameParser::reset() {
  n_ = 0;
  overflowed_ = false;
  frame_.seq = frame_.id = frame_.len = 0;
  frame_.payload = buf_;
}

// Takes one byte; returns true when it completed a verified frame.
bool FrameParser::feed(uint8_t byte) {
  if (byte != 0) {
    if (overflowed_) return false;
    if (n_ >= MAX_ENCODED) {
      overflowed_ = true;
      bump(counters.rx_overflows);
      return false;
    }
    buf_[n_++] = byte;
    return false;
  }
  bool good = false;
  if (overflowed_) {
    overflowed_ = false;
  } else if (n_ > 0) {                      // empty blocks (back-to-back delimiters) are idle fill
    good = finish();
  }
  n_ = 0;
  return good;
}

// Decodes and verifies the buffered block.
bool FrameParser::finish() {
  int16_t len = cobs::decode(buf_, n_, buf_);
  if (len < 0) {
    bump(counters.rx_cobs_errors);
    return false;
  }
  if (len < 4 || len > MAX_DECODED) {
    bump(counters.rx_length_errors);
    return false;
  }
  uint8_t body = (uint8_t)(len - 2);
  uint16_t want = (uint16_t)(buf_[body] | ((uint16_t)buf_[body + 1] << 8));
  if (crc16::compute(buf_, body) != want) {
    bump(counters.rx_crc_errors);
    return false;
  }
  ++counters.rx_frames;
  frame_.seq = buf_[0];
  frame_.id = buf_[1];
  frame_.len = (uint8_t)(body - 2);
  frame_.payload = buf_ + 2;
  return true;
}

}  // namespace link
