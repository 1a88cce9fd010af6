// On-board piecewise-linear setpoint profiles: up to TRAJECTORY_POINTS points per channel, loops, hold at the end.
// Points are stored compactly (time delta in ms as u16, pressure in 32 Pa units as i16: 4 B a point).
// Playback advances tick by tick in the sensor's count domain (the channel's control update advances it by the
// ticks since its last update): each segment's end point in counts and its slope as a Q16 increment per tick are
// prepared by the main loop (prepare(), outside the tick) as soon as the segment before it starts (into the second
// of two segment slots), so at a boundary the playback only switches slots; every other tick only counts down
// and adds the increment. When the preparation has not run by the boundary, the playback holds the previous end
// point for one tick; if it still has not run on the next tick, that tick converts the segment itself (the slow
// path).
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

// One segment of the playback.
struct Seg {
  int32_t inc;          // setpoint change per tick, Q6 counts << 16
  uint16_t left;        // ticks to the end of the segment (its boundary is the tick on which left is 1)
  uint16_t loops_left;  // loops still to play after this one (forever: unused)
  uint16_t end_c;       // count of point `seg` (the end of the segment)
  uint8_t seg;          // index of the point being approached (the last point once done)
};

// Playback of one channel's profile: the current segment and the next one, which prepare() (main loop) fills in
// as soon as the current one starts, so the boundary tick only switches `cur` over.
struct Play {
  uint8_t flags;         // DONE, FOREVER, READY (s[cur ^ 1] is prepared), HELD (a boundary was held), ENDS
  uint8_t cur;           // index of the current segment in s
  uint16_t next_from_c;  // count the next segment starts from: the setpoint on the boundary tick
  Seg s[2];
  uint8_t next_from;     // point the next segment starts from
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
// A boundary the main loop has not prepared (or one after a held tick): the general, slower step.
void boundary(Play& p, uint8_t ch, uint32_t& sp);
// advance() without its slow path: an add inside a segment, a switch to the prepared segment at a boundary;
// false when the boundary needs boundary() (not prepared, or held).
inline bool advance_fast(Play& p, uint32_t& sp) {
  const uint8_t f = p.flags;
  if (f & 1) return true;  // DONE
  Seg& c = p.cur ? p.s[1] : p.s[0];
  const uint16_t left = c.left;
  if (left > 1) {
    c.left = (uint16_t)(left - 1);
    sp += (uint32_t)c.inc;
    return true;
  }
  if (left == 1 && (f & (4 | 8)) == 4) {  // READY and not HELD: the boundary prepare() converted
    sp = (uint32_t)p.next_from_c << 16;
    p.cur ^= 1;
    p.flags = (uint8_t)((f & ~4) | ((f & 16) ? 1 : 0));  // ENDS: the prepared "segment" holds the last point
    return true;
  }
  return false;
}

// Advances the profile by one tick and updates the setpoint sp (once per tick while playing).
inline void advance(Play& p, uint8_t ch, uint32_t& sp) {
  if (!advance_fast(p, sp)) boundary(p, ch, sp);
}
// True when the profile finished its last loop and holds the last point.
inline bool finished(const Play& p) { return p.flags & 1; }
// True when the next segment is prepared (for tests).
inline bool prepared(const Play& p) { return p.flags & 4; }
// Pressure of channel ch's last point in Pa (what a finished profile holds).
int32_t last_pa(uint8_t ch);

}  // namespace trajectory
