// On-board piecewise-linear setpoint profiles: up to TRAJECTORY_POINTS points per channel, loops, hold at the end.
// Points are stored compactly (time delta in ms as u16, pressure in 32 Pa units as i16) to fit the RAM budget.
#pragma once
#include <stdint.h>

#include "config.h"
#include "generated/protocol.h"

namespace trajectory {

constexpr uint8_t POINTS = proto::TRAJECTORY_POINTS;
constexpr int32_t PA_PER_LSB = 32;
constexpr int32_t P_MIN = -32768L * PA_PER_LSB;
constexpr int32_t P_MAX = 32767L * PA_PER_LSB;

// Forgets every channel's points and stops playback.
void reset_all();
// Forgets channel ch's points.
void clear(uint8_t ch);
// Number of points loaded on channel ch.
uint8_t count(uint8_t ch);
// Stores point index at time_ms (since start) and pressure; returns a Status (nothing changes on refusal).
// Points are appended in order; re-sending the last point unchanged is accepted (a retried command).
uint8_t set_point(uint8_t ch, uint8_t index, uint32_t time_ms, int32_t pressure_pa);
// True when channel ch's profile can be started (at least one point and a duration > 0).
bool startable(uint8_t ch);
// Starts channel ch's profile at tick now, from pressure start_pa, repeating loops times (0 = forever).
void start(uint8_t ch, uint32_t now, float start_pa, uint16_t loops);
// Setpoint of channel ch at tick now (Pa); advances the segment and loop state.
float evaluate(uint8_t ch, uint32_t now);
// True when channel ch finished its last loop and holds the last point.
bool finished(uint8_t ch);

}  // namespace trajectory
