// On-board piecewise-linear setpoint profiles: up to TRAJECTORY_POINTS points per channel, loops, hold at the end.
// Points are stored compactly (time delta in ms as u16, pressure in 32 Pa units as i16: 4 B a point).
// Playback runs in the 1 kHz tick in the sensor's count domain: each segment's end point in counts and its slope
// as a Q16 increment per tick are prepared by the main loop (prepare(), outside the tick) as soon as the segment
// before it starts, so at a boundary the tick only swaps in the prepared values; every other tick only adds the
// increment. When the preparation has not run by the boundary, the tick holds the previous end point for one tick;
// if it still has not run on the next tick, that tick converts the segment itself (the slow path).
// The playback state (Play) lives in the channel's state.
#pragma once
#include <stdint.h>

#include "config.h"
#include "generated/protocol.h"

namespace trajectory {

constexpr uint8_t POINTS = proto::TRAJECTORY_POINTS;
constexpr int32_t PA_PER_LSB = 32;
constexpr int32_t P_MIN = -32768L * PA_PER_LSB;
constexpr int32_t P_MAX = 32767L * PA_PER_LSB;

// Playback of one channel's profile.
struct Play {
  int32_t inc;          // setpoint change per tick, Q6 counts << 16
  uint16_t elapsed;     // ticks into segment `seg`
  uint16_t loops_left;  // loops still to play after this one (forever: unused)
  uint16_t end_c;       // count of point `seg` (the end of the current segment)
  uint8_t seg;          // index of the point being approached (the last point once done)
  uint8_t flags;        // DONE, FOREVER, READY (next_* hold the prepared segment), HELD (a boundary was held)
  // The next segment, prepared by prepare() in the main loop.
  int32_t next_inc;     // its increment
  uint16_t next_from_c; // count it starts from (point next_from)
  uint16_t next_end_c;  // count of its end point next_seg
  uint8_t next_seg;
  uint8_t next_from;
};

// Forgets every channel's points.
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
// Starts channel ch's profile from count start_c, repeating loops times (0 = forever); sp (Q6 counts << 16)
// is set to the start; the first advance() after it is 1 ms into the profile.
void start(Play& p, uint8_t ch, uint16_t start_c, uint16_t loops, uint32_t& sp);
// Main loop: prepares the segment after the current one (end count and increment) if not done yet.
void prepare(Play& p, uint8_t ch);
// Advances the profile by one tick and updates the setpoint sp (once per tick while playing).
void advance(Play& p, uint8_t ch, uint32_t& sp);
// True when the profile finished its last loop and holds the last point.
inline bool finished(const Play& p) { return p.flags & 1; }
// True when the next segment is prepared (for tests).
inline bool prepared(const Play& p) { return p.flags & 4; }
// Pressure of channel ch's last point in Pa (what a finished profile holds).
int32_t last_pa(uint8_t ch);

}  // namespace trajectory
