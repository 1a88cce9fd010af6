#include "host_link.h"

#include "test_platform.h"

namespace host {

static uint8_t next_seq;
static std::vector<Reply> backlog;  // replies read while waiting for an ACK, kept for the test

// Reference CRC-16/CCITT-FALSE.
uint16_t ref_crc(const Bytes& data) {
  uint32_t crc = 0xFFFF;
  for (uint8_t b : data) {
    for (int i = 7; i >= 0; --i) {
      bool bit = ((b >> i) & 1) ^ ((crc >> 15) & 1);
      crc = (crc << 1) & 0xFFFF;
      if (bit) crc ^= 0x1021;
    }
  }
  return (uint16_t)crc;
}

// Reference COBS encoder (groups of up to 254 non-zero bytes).
Bytes ref_cobs_encode(const Bytes& in) {
  Bytes out;
  Bytes group;
  for (size_t i = 0; i <= in.size(); ++i) {
    bool end = i == in.size();
    if (end || in[i] == 0) {
      out.push_back((uint8_t)(group.size() + 1));
      out.insert(out.end(), group.begin(), group.end());
      group.clear();
      continue;
    }
    group.push_back(in[i]);
    if (group.size() == 254) {
      out.push_back(0xFF);
      out.insert(out.end(), group.begin(), group.end());
      group.clear();
      // a full group is not followed by an implied zero; if the input ends here, no extra group is needed
      if (i + 1 == in.size()) return out;
    }
  }
  return out;
}

// Reference COBS decoder.
bool ref_cobs_decode(const Bytes& in, Bytes& out) {
  out.clear();
  size_t i = 0;
  while (i < in.size()) {
    uint8_t code = in[i++];
    if (code == 0 || i + code - 1 > in.size()) return false;
    for (uint8_t k = 1; k < code; ++k) {
      if (in[i] == 0) return false;
      out.push_back(in[i++]);
    }
    if (code < 0xFF && i < in.size()) out.push_back(0);
  }
  return true;
}

// A complete wire frame.
Bytes frame(uint8_t seq, uint8_t id, const Bytes& payload) {
  Bytes raw{seq, id};
  raw.insert(raw.end(), payload.begin(), payload.end());
  uint16_t crc = ref_crc(raw);
  raw.push_back((uint8_t)crc);
  raw.push_back((uint8_t)(crc >> 8));
  Bytes enc = ref_cobs_encode(raw);
  enc.push_back(0);
  return enc;
}

// Parses every complete frame on the wire.
std::vector<Reply> take_replies(int* bad) {
  std::vector<Reply> out = backlog;
  backlog.clear();
  Bytes& w = sim::tx_wire;
  size_t start = 0;
  for (size_t i = 0; i < w.size(); ++i) {
    if (w[i] != 0) continue;
    Bytes block(w.begin() + start, w.begin() + i), dec;
    start = i + 1;
    if (block.empty()) continue;
    if (!ref_cobs_decode(block, dec) || dec.size() < 4) {
      if (bad) ++*bad;
      continue;
    }
    uint16_t crc = (uint16_t)(dec[dec.size() - 2] | (dec[dec.size() - 1] << 8));
    dec.resize(dec.size() - 2);
    if (ref_crc(dec) != crc) {
      if (bad) ++*bad;
      continue;
    }
    Reply r;
    r.seq = dec[0];
    r.id = dec[1];
    r.payload.assign(dec.begin() + 2, dec.end());
    out.push_back(r);
  }
  w.erase(w.begin(), w.begin() + start);
  return out;
}

// Queues a command.
uint8_t send(uint8_t id, const Bytes& payload) {
  uint8_t seq = next_seq++;
  Bytes f = frame(seq, id, payload);
  sim::rx_queue.insert(sim::rx_queue.end(), f.begin(), f.end());
  return seq;
}

// Sends a command and waits for its ACK.
uint8_t command(uint8_t id, const Bytes& payload, Reply* data, uint32_t max_ticks) {
  uint8_t seq = send(id, payload);
  std::vector<Reply> kept;
  uint8_t status = 0xEE;
  for (uint32_t t = 0; t < max_ticks && status == 0xEE; ++t) {
    sim::step();
    for (const Reply& r : take_replies()) {
      if (r.id == proto::MSG_ACK && r.payload.size() == 3 && r.payload[0] == seq && r.payload[1] == id) {
        status = r.payload[2];
      } else if (data && r.id != proto::MSG_ACK && r.id != proto::MSG_TELEMETRY) {
        *data = r;
      } else {
        kept.push_back(r);
      }
    }
  }
  backlog.insert(backlog.end(), kept.begin(), kept.end());
  return status;
}

// SET_SETTING.
uint8_t set_setting(uint8_t id, uint8_t ch, float v) {
  proto::SetSettingMsg m{id, ch, v};
  return command(proto::MSG_SET_SETTING, payload(m));
}

// GET_SETTING (NaN when refused).
float get_setting(uint8_t id, uint8_t ch) {
  proto::GetSettingMsg m{id, ch};
  Reply r{};
  if (command(proto::MSG_GET_SETTING, payload(m), &r) != 0) return 0.0f / 0.0f;
  proto::SettingMsg s;
  if (!proto::decode(r.payload.data(), (uint8_t)r.payload.size(), s)) return 0.0f / 0.0f;
  return s.value;
}

// Latest telemetry in rs.
bool last_telemetry(const std::vector<Reply>& rs, proto::TelemetryMsg& t) {
  bool found = false;
  for (const Reply& r : rs)
    if (r.id == proto::MSG_TELEMETRY && proto::decode(r.payload.data(), (uint8_t)r.payload.size(), t, cfg::CHANNELS))
      found = true;
  return found;
}

}  // namespace host
