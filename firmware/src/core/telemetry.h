// Telemetry at the host-chosen rate: scheduled by the tick, built and queued by poll, never blocking.
#pragma once
#include <stdint.h>

namespace telemetry {

constexpr uint16_t MAX_RATE = 1000;  // Hz (one frame per tick)

// Telemetry off, counter at 0.
void reset();
// Sets the rate in Hz (caller checks <= MAX_RATE).
void set_rate(uint16_t hz);
// Current rate in Hz.
uint16_t rate();
// Called every tick: marks a frame due at the configured rate.
void tick();
// Sends a due frame if any; when the UART queue lacks room the frame is dropped and counted (counter still
// advances, so the host sees the gap).
void poll();
// Payload length of a telemetry frame.
uint8_t payload_size();
// Builds the payload of the current state into out; returns its length.
uint8_t build(uint8_t* out);

}  // namespace telemetry
