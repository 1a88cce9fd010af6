#include "telemetry.h"

#include "channel.h"
#include "config.h"
#include "frame_writer.h"
#include "generated/protocol.h"
#include "link_counters.h"
#include "platform.h"
#include "pump.h"
#include "safety.h"
#include "sensors.h"
#include "settings.h"

namespace telemetry {

using namespace proto;

static uint16_t hz;
static uint16_t acc;
static bool due;
static uint16_t counter;

// Telemetry off.
void reset() {
  hz = 0;
  acc = 0;
  due = false;
  counter = 0;
}

// Sets the rate in Hz.
void set_rate(uint16_t r) {
  hz = r;
  acc = 0;
  due = false;
}

// Current rate in Hz.
uint16_t rate() { return hz; }

// Marks a frame due at the configured rate (phase accumulator: exact average rate for any hz <= 1000).
void tick() {
  if (hz == 0) return;
  acc = (uint16_t)(acc + hz);
  if (acc >= cfg::TICK_HZ) {
    acc = (uint16_t)(acc - cfg::TICK_HZ);
    due = true;
  }
}

// Payload length of a telemetry frame.
uint8_t payload_size() { return (uint8_t)(TELEMETRY_LEN + cfg::CHANNELS * TELEMETRY_CHANNEL_LEN); }

// Pa Q8 as the wire's i16 at 32 Pa per LSB, rounded and saturated: (q8 + 4096) >> 13 in [-32768, 32767], put
// together from the sum's bytes (the top one for the range; bits 13..28 as 8-bit shifts by 3 and 5) because the
// AVR shifts a 32-bit value one bit at a time.
__attribute__((always_inline)) static inline int16_t pa32(int32_t q8) {
  uint32_t t = (uint32_t)(q8 + 4096);
  uint8_t b1 = (uint8_t)(t >> 8), b2 = (uint8_t)(t >> 16), b3 = (uint8_t)(t >> 24);
  if ((int8_t)b3 >= 0x10) return 32767;   // t >= 2^28: the quotient >= 32768
  if ((int8_t)b3 < -0x10) return -32768;  // t < -2^28: the quotient < -32768
  uint8_t lo = (uint8_t)((uint8_t)(b2 << 3) | (uint8_t)(b1 >> 5));
  uint8_t hi = (uint8_t)((uint8_t)(b3 << 3) | (uint8_t)(b2 >> 5));
  return (int16_t)((uint16_t)hi << 8 | lo);
}

// Builds the telemetry payload.
uint8_t build(uint8_t* out) {
  TelemetryMsg m;
  m.counter = counter;
  m.time = platform::micros();
  uint8_t flags = 0;
  if (pump::running()) flags |= 1 << Flag::PUMP_ON;
  if (safety::session_open()) flags |= 1 << Flag::SESSION_OPEN;
  bool fitted = sensors::supply_fitted();
  if (fitted) flags |= 1 << Flag::SUPPLY_FITTED;
  if (safety::latched()) flags |= 1 << Flag::FAULT_LATCHED;
  m.flags = flags;
  m.faults = safety::faults();
  m.supply = fitted ? pa32(sensors::pressure_q8(sensors::SUPPLY)) : 0;
  m.rx_errors = link::rx_errors();
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    m.ch[c].pressure = pa32(sensors::pressure_q8(c));
    m.ch[c].setpoint = pa32(channel::setpoint_q8(c));
    m.ch[c].duty = channel::command(c);
    m.ch[c].mode_fault = (uint8_t)((channel::mode(c) << 5) | (safety::channel_faults(c) & 0x1F));
  }
  return encode(m, out, cfg::CHANNELS);
}

// Sends a due frame if any.
void poll() {
  if (!due) return;
  due = false;
  uint8_t payload[MAX_PAYLOAD];
  uint8_t n = build(payload);
  if (platform::uart_tx_free() < (uint16_t)(link::wire_size(n) + link::wire_size(ACK_LEN))) {
    link::bump(link::counters.tx_dropped);  // keep room for an ACK; never wait (commands wait for REPLY_RESERVE)
  } else {
    link::send(MSG_TELEMETRY, payload, n);
  }
  ++counter;
}

}  // namespace telemetry
