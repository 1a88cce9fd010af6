// COBS, CRC-16 and frame-parser cases (every parser error path).
#include <string.h>

#include "check.h"
#include "cobs.h"
#include "crc16.h"
#include "frame_parser.h"
#include "host_link.h"
#include "link_counters.h"
#include "test_platform.h"

using host::Bytes;

// Encodes with the core and returns the bytes.
static Bytes core_cobs(const Bytes& in) {
  uint8_t out[300];
  uint8_t n = cobs::encode(in.data(), (uint8_t)in.size(), out);
  return Bytes(out, out + n);
}

TEST(cobs_vectors) {
  CHECK((core_cobs({}) == Bytes{0x01}));
  CHECK((core_cobs({0x00}) == Bytes{0x01, 0x01}));
  CHECK((core_cobs({0x00, 0x00}) == Bytes{0x01, 0x01, 0x01}));
  CHECK((core_cobs({0x11, 0x22, 0x00, 0x33}) == Bytes{0x03, 0x11, 0x22, 0x02, 0x33}));
  CHECK((core_cobs({0x11, 0x22, 0x33, 0x44}) == Bytes{0x05, 0x11, 0x22, 0x33, 0x44}));
  CHECK((core_cobs({0x11, 0x00, 0x00, 0x00}) == Bytes{0x02, 0x11, 0x01, 0x01, 0x01}));
  Bytes big(253);
  for (size_t i = 0; i < big.size(); ++i) big[i] = (uint8_t)(1 + i % 255);
  Bytes enc = core_cobs(big);
  CHECK(enc.size() == 254 && enc[0] == 0xFE);
  CHECK(cobs::encoded_size(68) == 69);
}

TEST(cobs_roundtrip_and_malformed) {
  uint32_t x = 12345;
  for (int k = 0; k < 2000; ++k) {
    Bytes in(k % 200);
    for (auto& b : in) {
      x = x * 1103515245u + 12345u;
      b = (x >> 16) % 4 == 0 ? 0 : (uint8_t)(x >> 8);
    }
    Bytes enc = core_cobs(in);
    bool no_zero = true;
    for (uint8_t b : enc) no_zero = no_zero && b != 0;
    CHECK(no_zero);
    CHECK(enc == host::ref_cobs_encode(in) || in.size() >= 254);
    uint8_t dec[300];
    int16_t n = cobs::decode(enc.data(), (uint8_t)enc.size(), dec);
    CHECK(n == (int16_t)in.size() && (in.empty() || memcmp(dec, in.data(), in.size()) == 0));
  }
  uint8_t d[16];
  const uint8_t past_end[] = {0x05, 0x11, 0x22};
  CHECK(cobs::decode(past_end, 3, d) == -1);
  const uint8_t inner_zero[] = {0x03, 0x11, 0x00};
  CHECK(cobs::decode(inner_zero, 3, d) == -1);
  const uint8_t zero_code[] = {0x00};
  CHECK(cobs::decode(zero_code, 1, d) == -1);
}

TEST(crc_vectors) {
  const char* s = "123456789";
  CHECK(crc16::compute((const uint8_t*)s, 9) == 0x29B1);  // CRC-16/CCITT-FALSE check value
  CHECK(crc16::compute(nullptr, 0) == 0xFFFF);
  uint8_t a[] = {0x01, 0x02, 0x03, 0x04, 0x05};
  CHECK(crc16::compute(a + 2, 3, crc16::compute(a, 2)) == crc16::compute(a, 5));
  CHECK(crc16::compute(a, 5) == host::ref_crc(Bytes(a, a + 5)));
}

TEST(crc_update_equals_the_bitwise_definition) {
  // The folded byte step against poly 0x1021 shifted in bit by bit, for every CRC value and every byte.
  uint32_t bad = 0;
  for (uint32_t crc = 0; crc <= 0xFFFF; ++crc) {
    for (uint32_t b = 0; b <= 0xFF; ++b) {
      uint16_t r = (uint16_t)(crc ^ (b << 8));
      for (int i = 0; i < 8; ++i) r = (r & 0x8000) ? (uint16_t)((r << 1) ^ 0x1021) : (uint16_t)(r << 1);
      if (crc16::update((uint16_t)crc, (uint8_t)b) != r) ++bad;
    }
  }
  CHECK_MSG(bad == 0, "bad=%u", (unsigned)bad);
}

// Feeds bytes to a parser; returns the number of frames it yielded.
static int feed(link::FrameParser& p, const Bytes& b) {
  int n = 0;
  for (uint8_t x : b) n += p.feed(x) ? 1 : 0;
  return n;
}

TEST(parser_good_frame) {
  link::FrameParser p;
  p.reset();
  link::reset();
  CHECK(feed(p, host::frame(7, 0x11, {1, 2, 0, 4, 5})) == 1);
  CHECK(p.frame().seq == 7 && p.frame().id == 0x11 && p.frame().len == 5 && p.frame().payload[2] == 0);
  CHECK(link::counters.rx_frames == 1);
  CHECK(feed(p, {0, 0, 0}) == 0);  // idle delimiters are not errors
  CHECK(link::rx_errors() == 0);
}

TEST(parser_bad_crc) {
  link::FrameParser p;
  p.reset();
  link::reset();
  Bytes raw{1, 0x02, 0x00, 0x00};  // crc left wrong on purpose
  Bytes f = host::ref_cobs_encode(raw);
  f.push_back(0);
  CHECK(feed(p, f) == 0);
  CHECK(link::counters.rx_crc_errors == 1 && link::counters.rx_frames == 0);
  Bytes g = host::frame(1, 0x02, {});
  g[2] ^= 0x40;  // one bit in the CRC
  CHECK(feed(p, g) == 0 && link::counters.rx_crc_errors == 2);
}

TEST(parser_cobs_error) {
  link::FrameParser p;
  p.reset();
  link::reset();
  CHECK(feed(p, {0x09, 0x01, 0x02, 0x00}) == 0);  // code points past the end
  CHECK(link::counters.rx_cobs_errors == 1);
  CHECK(feed(p, host::frame(2, 0x01, {})) == 1);  // resynchronised at the delimiter
}

TEST(parser_bad_length) {
  link::FrameParser p;
  p.reset();
  link::reset();
  CHECK(feed(p, {0x03, 0x01, 0x02, 0x00}) == 0);  // decodes to 2 bytes: no room for crc
  CHECK(feed(p, {0x02, 0x05, 0x01, 0x00}) == 0);  // decodes to 2 bytes (0x05 0x00)
  CHECK(link::counters.rx_length_errors == 2);
}

TEST(parser_overflow_resync) {
  link::FrameParser p;
  p.reset();
  link::reset();
  Bytes junk(link::FrameParser::MAX_ENCODED + 50, 0x33);
  junk.push_back(0);
  CHECK(feed(p, junk) == 0);
  CHECK(link::counters.rx_overflows == 1);
  // A frame of MAX payload from the schema is longer than the receive buffer: counted as an overflow too.
  CHECK(feed(p, host::frame(1, 0x10, Bytes(link::RX_MAX_PAYLOAD + 1, 7))) == 0);
  CHECK(link::counters.rx_overflows == 2);
  CHECK(feed(p, host::frame(3, 0x10, Bytes(link::RX_MAX_PAYLOAD, 7))) == 1);  // exactly fits
  CHECK(feed(p, host::frame(4, 0x02, {})) == 1 && p.frame().seq == 4);
}

TEST(dispatch_unknown_and_bad_length) {
  host::take_replies();
  CHECK(host::command(0x7E, {}) == proto::Status::UNKNOWN_MESSAGE);
  CHECK(host::command(proto::MSG_ACK, {1, 2, 3}) == proto::Status::UNKNOWN_MESSAGE);  // device->host id
  CHECK(link::counters.rx_unknown == 2);
  CHECK(host::command(proto::MSG_SET_MODE, {0}) == proto::Status::BAD_LENGTH);
  CHECK(host::command(proto::MSG_HEARTBEAT, {0}) == proto::Status::BAD_LENGTH);
  CHECK(link::counters.rx_length_errors == 2);
  CHECK(link::counters.rx_refused == 0);
  CHECK(host::command(proto::MSG_SET_MODE, {9, 0}) == proto::Status::BAD_CHANNEL);
  CHECK(link::counters.rx_refused == 1);
}
