#include "cobs.h"

namespace cobs {

// Encodes n bytes of in into out; returns the encoded length.
uint8_t encode(const uint8_t* in, uint8_t n, uint8_t* out) {
  Encoder e(out);
  for (uint8_t r = 0; r < n; ++r) e.put(in[r]);
  return e.finish();
}

// Decodes n encoded bytes into out (in-place allowed); returns the length or -1 when malformed.
int16_t decode(const uint8_t* in, uint8_t n, uint8_t* out) {
  uint8_t r = 0;
  uint8_t w = 0;
  while (r < n) {
    uint8_t code = in[r];
    if (code == 0) return -1;                    // a zero can never appear inside an encoded block
    if ((uint16_t)r + code > n) return -1;       // code points past the end of the block
    ++r;
    for (uint8_t i = 1; i < code; ++i) {
      uint8_t b = in[r++];
      if (b == 0) return -1;
      out[w++] = b;
    }
    if (code != 0xFF && r < n) out[w++] = 0;
  }
  return w;
}

}  // namespace cobs
