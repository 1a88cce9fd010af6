// Consistent Overhead Byte Stuffing: removes every 0x00 from a block so 0x00 can delimit frames.
#pragma once
#include <stdint.h>

namespace cobs {
// Encoded size of n input bytes (n <= 253: one code byte of overhead).
constexpr uint8_t encoded_size(uint8_t n) { return (uint8_t)(n + 1 + n / 254); }

// Encodes a block one byte at a time into out (room for encoded_size of the bytes it is given): the code byte
// of the current run is written where the run started when the run ends (a zero, 254 bytes, or finish()).
class Encoder {
 public:
  // Starts a block at out.
  explicit Encoder(uint8_t* out) : out_(out), code_at_(out), w_(out + 1), code_(1) {}
  // Encodes one byte.
  __attribute__((always_inline)) void put(uint8_t b) {
    if (b == 0) {
      end_run();
    } else {
      *w_++ = b;
      if (++code_ == 0xFF) end_run();
    }
  }
  // Ends the block; returns the encoded length.
  uint8_t finish() {
    *code_at_ = code_;
    return (uint8_t)(w_ - out_);
  }

 private:
  // Writes the current run's code (its length + 1) and starts the next run.
  __attribute__((always_inline)) void end_run() {
    *code_at_ = code_;
    code_at_ = w_++;
    code_ = 1;
  }
  uint8_t* out_;
  uint8_t* code_at_;  // where the current run's code byte goes
  uint8_t* w_;        // next output position
  uint8_t code_;      // the current run's code: its length + 1
};

// Encodes n bytes (n <= 253) of in into out (room for encoded_size(n)); returns the encoded length.
uint8_t encode(const uint8_t* in, uint8_t n, uint8_t* out);
// Decodes n encoded bytes (no delimiter) into out (may equal in); returns the length or -1 when malformed.
int16_t decode(const uint8_t* in, uint8_t n, uint8_t* out);
}  // namespace cobs
