#include "fuzz.h"

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <random>

#include "frame_parser.h"
#include "generated/protocol.h"
#include "host_link.h"
#include "link_counters.h"
#include "test_platform.h"

namespace fuzz {

using host::Bytes;

enum Kind { INTACT, MUTATED, GARBAGE, OVERLONG };

struct Gen {
  std::mt19937 rng;
  // Seeds the generator.
  explicit Gen(unsigned long seed) : rng((uint32_t)seed) {}
  // A number 0..n-1.
  uint32_t below(uint32_t n) { return (uint32_t)(rng() % n); }
  // A random byte.
  uint8_t byte() { return (uint8_t)rng(); }

  // A valid frame: mostly known command ids with their exact length, sometimes anything.
  Bytes valid() {
    static const uint8_t ids[] = {0x01, 0x02, 0x03, 0x10, 0x11, 0x12, 0x13, 0x14, 0x15, 0x16, 0x18,
                                  0x19, 0x20, 0x21, 0x23, 0x24, 0x80, 0x81, 0x7F, 0xFF};
    static const uint8_t lens[] = {0, 0, 1, 2, 5, 3, 9, 1, 10, 3, 0, 2, 2, 6, 0, 0, 3, 23, 4, 1};
    uint32_t k = below(sizeof(ids));
    uint8_t len = below(4) == 0 ? (uint8_t)below(link::RX_MAX_PAYLOAD + 1) : lens[k];
    if (len > link::RX_MAX_PAYLOAD) len = link::RX_MAX_PAYLOAD;  // longer ones are the overlong kind, not intact
    Bytes p(len);
    for (auto& b : p) b = below(3) == 0 ? 0 : byte();
    return host::frame(byte(), ids[k], p);
  }

  // Applies 1..3 random mutations to a frame.
  Bytes mutate(Bytes f) {
    uint32_t count = 1 + below(3);
    for (uint32_t m = 0; m < count && !f.empty(); ++m) {
      uint32_t at = below((uint32_t)f.size());
      switch (below(6)) {
        case 0: f[at] ^= (uint8_t)(1u << below(8)); break;              // bit flip
        case 1: f[at] = byte(); break;                                   // byte replaced
        case 2: f.insert(f.begin() + at, byte()); break;                 // byte inserted
        case 3: f.erase(f.begin() + at); break;                          // byte deleted
        case 4: f.resize(at); break;                                     // truncated
        default: f.insert(f.begin() + at, 0); break;                     // stray delimiter
      }
    }
    return f;
  }

  // Random bytes that are not a frame.
  Bytes garbage() {
    Bytes g(1 + below(80));
    for (auto& b : g) b = below(8) == 0 ? 0 : byte();
    return g;
  }

  // A frame longer than the receive buffer.
  Bytes overlong() {
    Bytes g(link::FrameParser::MAX_ENCODED + 1 + below(200));
    for (auto& b : g) b = (uint8_t)(1 + below(255));
    g.push_back(0);
    return g;
  }
};

struct Counts {
  unsigned long frames = 0, intact = 0, intact_rejected = 0, mutated = 0, mutated_unchanged = 0,
                crc_collisions = 0, garbage = 0, overlong = 0, verified = 0, unverified_acted = 0, bytes = 0;
};

// True when block (bytes between delimiters) decodes, fits and CRC-checks with the reference implementation.
static bool reference_ok(const Bytes& block, Bytes& body) {
  Bytes dec;
  if (block.size() > link::FrameParser::MAX_ENCODED) return false;
  if (!host::ref_cobs_decode(block, dec) || dec.size() < 4) return false;
  body.assign(dec.begin(), dec.end() - 2);
  uint16_t crc = (uint16_t)(dec[dec.size() - 2] | (dec[dec.size() - 1] << 8));
  return host::ref_crc(body) == crc;
}

// True when block verifies independently and the parser's frame is exactly what it holds.
static bool independently_verified(const Bytes& block, const link::Frame& f) {
  Bytes body;
  if (!reference_ok(block, body)) return false;
  if (body[0] != f.seq || body[1] != f.id || body.size() - 2 != f.len) return false;
  for (uint8_t i = 0; i < f.len; ++i)
    if (body[2 + i] != f.payload[i]) return false;
  return true;
}

// Parser-level fuzz: every frame the parser yields must be independently verified; every intact frame accepted.
static void parser_fuzz(unsigned long n, Gen& g, Counts& c) {
  link::FrameParser parser;
  parser.reset();
  Bytes block;               // bytes since the last delimiter
  Kind owner_kind = GARBAGE; // the generated frame the current block started in
  Bytes owner_original;
  for (unsigned long i = 0; i < n; ++i) {
    Kind kind = (Kind)(g.below(10) < 3 ? INTACT : g.below(10) < 7 ? MUTATED : g.below(4) ? GARBAGE : OVERLONG);
    Bytes f, original;
    switch (kind) {
      case INTACT: f = g.valid(); ++c.intact; break;
      case MUTATED: original = g.valid(); f = g.mutate(original); ++c.mutated; break;
      case GARBAGE: f = g.garbage(); ++c.garbage; break;
      default: f = g.overlong(); ++c.overlong; break;
    }
    ++c.frames;
    f.insert(f.begin(), 0);  // the host resynchronises with a delimiter before each frame
    bool intact_accepted = false;
    for (uint8_t b : f) {
      ++c.bytes;
      bool got = parser.feed(b);
      if (b != 0) {
        if (block.empty()) {
          owner_kind = kind;
          owner_original = original;
        }
        block.push_back(b);
        continue;
      }
      if (got) {
        ++c.verified;
        if (!independently_verified(block, parser.frame())) ++c.unverified_acted;
        if (owner_kind == INTACT) intact_accepted = true;
        if (owner_kind != INTACT) {
          // A mutation may leave the frame itself intact (a stray 0x00 before it, a cut trailing delimiter);
          // anything else that passes is a CRC-16 collision (about 1 in 65536 of the damaged frames).
          bool same = owner_kind == MUTATED && owner_original.size() > 1 &&
                      block == Bytes(owner_original.begin(), owner_original.end() - 1);
          if (same) ++c.mutated_unchanged; else ++c.crc_collisions;
        }
      }
      block.clear();
    }
    if (kind == INTACT && !intact_accepted) ++c.intact_rejected;
  }
}

// App-level fuzz: the same kind of stream through the UART into the whole core; the core must survive, answer
// only verified frames, and count what it rejected.
static bool app_fuzz(unsigned long n, Gen& g, unsigned long* acks_out, unsigned long* verified_out) {
  sim::reset(true);
  sim::boot();
  sim::tx_bytes_per_tick = 1000;  // drain fast so replies are never the bottleneck here
  unsigned long verified_blocks = 0;
  unsigned long acks = 0;
  Bytes block, body;  // what should verify, judged by the reference decoder alone
  for (unsigned long i = 0; i < n; ++i) {
    Bytes f = g.below(2) ? g.valid() : g.below(3) ? g.mutate(g.valid()) : g.garbage();
    f.insert(f.begin(), 0);
    // Keep latched states from freezing the fuzz into one corner: clear now and then.
    if (g.below(50) == 0) {
      Bytes clear = host::frame(g.byte(), proto::MSG_CLEAR_FAULTS, Bytes());
      f.insert(f.end(), clear.begin(), clear.end());
    }
    for (uint8_t b : f) {
      sim::rx_queue.push_back(b);
      if (b != 0) {
        block.push_back(b);
        continue;
      }
      if (!block.empty() && reference_ok(block, body)) ++verified_blocks;
      block.clear();
    }
    sim::step();
    for (const host::Reply& r : host::take_replies())
      if (r.id == proto::MSG_ACK) ++acks;
  }
  for (int t = 0; t < 5000 && !sim::rx_queue.empty(); ++t) sim::step();
  sim::run(10);
  for (const host::Reply& r : host::take_replies())
    if (r.id == proto::MSG_ACK) ++acks;
  *acks_out = acks;
  *verified_out = verified_blocks;
  return link::counters.rx_frames == verified_blocks && acks == verified_blocks;
}

// Runs the fuzz and prints a JSON line.
int run(unsigned long n, unsigned long seed) {
  Gen g(seed);
  Counts c;
  clock_t t0 = clock();
  parser_fuzz(n, g, c);
  double secs = (double)(clock() - t0) / CLOCKS_PER_SEC;
  unsigned long app_n = n / 20 < 20000 ? n / 20 : 20000;
  unsigned long acks = 0, app_verified = 0;
  bool app_ok = app_fuzz(app_n, g, &acks, &app_verified);
  printf("{\"frames\": %lu, \"bytes\": %lu, \"intact\": %lu, \"intact_rejected\": %lu, \"mutated\": %lu, "
         "\"mutated_unchanged\": %lu, \"crc_collisions\": %lu, \"garbage\": %lu, \"overlong\": %lu, \"verified\": %lu, "
         "\"unverified_acted\": %lu, \"seconds\": %.4f, \"frames_per_s\": %.0f, \"app_frames\": %lu, "
         "\"app_verified\": %lu, \"app_rx_frames\": %lu, \"app_acks\": %lu, \"app_ok\": %s}\n",
         c.frames, c.bytes, c.intact, c.intact_rejected, c.mutated, c.mutated_unchanged, c.crc_collisions, c.garbage, c.overlong,
         c.verified, c.unverified_acted, secs, secs > 0 ? c.frames / secs : 0.0, app_n, app_verified,
         (unsigned long)link::counters.rx_frames, acks, app_ok ? "true" : "false");
  return (c.unverified_acted == 0 && c.intact_rejected == 0 && app_ok) ? 0 : 1;
}

}  // namespace fuzz
