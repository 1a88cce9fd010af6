#include "trajectory.h"

#include "recip.h"
#include "sensors.h"

namespace trajectory {

using proto::Status::OK;

struct Point {
  uint16_t dt_ms;  // time from the previous point (point 0: from the start)
  int16_t p;       // pressure / PA_PER_LSB
};

constexpr uint8_t DONE = 1, FOREVER = 2, READY = 4, HELD = 8, ENDS = 16;  // advance() (trajectory.h) uses the numbers

static Point points[cfg::CHANNELS][POINTS];
static uint8_t n[cfg::CHANNELS];

// Absolute time (ms from start) of channel ch's last point.
static uint32_t last_time(uint8_t ch) {
  uint32_t t = 0;
  for (uint8_t i = 0; i < n[ch]; ++i) t += points[ch][i].dt_ms;
  return t;
}

// Forgets every channel's points.
void reset_all() {
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) clear(c);
}

// Forgets channel ch's points.
void clear(uint8_t ch) { n[ch] = 0; }

// Number of points loaded on channel ch.
uint8_t count(uint8_t ch) { return n[ch]; }

// Stores point index of channel ch.
uint8_t set_point(uint8_t ch, uint8_t index, uint32_t time_ms, int32_t pressure_pa) {
  using namespace proto::Status;
  if (index >= POINTS) return TRAJECTORY_FULL;
  if (pressure_pa < P_MIN || pressure_pa > P_MAX) return OUT_OF_RANGE;
  int16_t p = (int16_t)(pressure_pa >= 0 ? (pressure_pa + PA_PER_LSB / 2) / PA_PER_LSB
                                         : -((-pressure_pa + PA_PER_LSB / 2) / PA_PER_LSB));
  uint32_t prev = last_time(ch);
  if (n[ch] > 0 && index == n[ch] - 1) {  // retry of the last point: accepted only when identical
    return (time_ms == prev && p == points[ch][index].p) ? OK : TRAJECTORY_INVALID;
  }
  if (index != n[ch]) return TRAJECTORY_INVALID;
  if (n[ch] > 0 && time_ms <= prev) return TRAJECTORY_INVALID;
  if (time_ms - prev > 0xFFFFu) return OUT_OF_RANGE;
  points[ch][index].dt_ms = (uint16_t)(time_ms - prev);
  points[ch][index].p = p;
  n[ch] = (uint8_t)(index + 1);
  return OK;
}

// True when channel ch's profile can be started.
bool startable(uint8_t ch) { return n[ch] > 0 && last_time(ch) > 0; }

// Pressure of channel ch's last point in Pa.
int32_t last_pa(uint8_t ch) { return n[ch] ? (int32_t)points[ch][n[ch] - 1].p * PA_PER_LSB : 0; }

// Count of point i of channel ch.
static uint16_t point_count(uint8_t ch, uint8_t i) { return sensors::count_for_p32(ch, points[ch][i].p); }

// Increment per tick (Q6 counts << 16) from c0 to c1 over dt ticks: |c1 - c0| * 2^16 / dt without a division
// (never above the exact slope, so the ramp never overshoots c1; dt <= 1: the segment ends before it is added).
static int32_t increment(uint16_t c0, uint16_t c1, uint16_t dt) {
  if (dt <= 1 || c0 == c1) return 0;
  bool down = c1 < c0;
  uint32_t q = recip::scaled(down ? (uint16_t)(c0 - c1) : (uint16_t)(c1 - c0), dt);  // < 2^31 for dt >= 2
  return down ? -(int32_t)q : (int32_t)q;
}

// The current segment of p.
static inline Seg& now(Play& p) { return p.s[p.cur]; }
// The current segment of p (read only).
static inline const Seg& now(const Play& p) { return p.s[p.cur]; }

// Enters segment seg from count c0 (point `from`), el ticks already into it; end = count of point seg.
static void enter(Play& p, uint8_t ch, uint8_t seg, uint16_t c0, uint16_t end, int32_t inc, uint16_t el,
                  uint32_t& sp) {
  Seg& c = now(p);
  c.seg = seg;
  c.left = (uint16_t)(points[ch][seg].dt_ms - el);
  c.end_c = end;
  c.inc = inc;
  p.flags &= (uint8_t)~(READY | HELD);
  sp = (uint32_t)c0 << 16;
  for (; el; --el) sp += (uint32_t)inc;  // el is 0, or 1 after a held boundary (never reaches the end: el < dt)
}

// Segment that follows the end of segment seg with el ticks left over: its index (seg) and start point (from);
// false when the profile ends there. loops_left is updated in `loops`.
static bool next_segment(const Play& p, uint8_t ch, uint8_t& seg, uint8_t& from, uint16_t& el, uint16_t& loops) {
  const Point* pts = points[ch];
  do {  // at most twice, or a few times after a held boundary: only point 0 may have dt 0
    el = (uint16_t)(el - pts[seg].dt_ms);
    from = seg;
    if (++seg >= n[ch]) {
      if (!(p.flags & FOREVER)) {
        if (loops == 0) return false;
        --loops;
      }
      seg = 0;
    }
  } while (el >= pts[seg].dt_ms);
  return true;
}

// Count of point i, known without a conversion when it is the current segment's end.
static uint16_t count_of(const Play& p, uint8_t ch, uint8_t i) {
  return i == now(p).seg ? now(p).end_c : point_count(ch, i);
}

// The profile ends at point from: holds its count.
static void finish(Play& p, uint8_t ch, uint8_t from, uint32_t& sp) {
  Seg& c = now(p);
  p.flags |= DONE;
  c.inc = 0;
  sp = (uint32_t)count_of(p, ch, from) << 16;
  c.seg = from;
}

// Starts channel ch's profile (a first point at 0 ms is passed here: the first tick is 1 ms into the profile).
void start(Play& p, uint8_t ch, uint16_t start_c, uint16_t loops, uint32_t& sp) {
  p.cur = 0;
  p.flags = loops == 0 ? FOREVER : 0;
  Seg& c = now(p);
  c.loops_left = loops == 0 ? 0 : (uint16_t)(loops - 1);
  uint16_t end = point_count(ch, 0);
  enter(p, ch, 0, start_c, end, increment(start_c, end, points[ch][0].dt_ms), 0, sp);
  if (c.left != 0) return;
  uint8_t seg = 0, from;
  uint16_t el = 0, lp = c.loops_left;
  if (!next_segment(p, ch, seg, from, el, lp)) return finish(p, ch, from, sp);
  c.loops_left = lp;
  uint16_t c1 = point_count(ch, seg);
  enter(p, ch, seg, end, c1, increment(end, c1, points[ch][seg].dt_ms), el, sp);
}

// Main loop: prepares the segment after the current one in the other slot.
void prepare(Play& p, uint8_t ch) {
  if (p.flags & (DONE | READY)) return;
  const Seg& c = now(p);
  Seg& nx = p.s[p.cur ^ 1];
  uint8_t seg = c.seg, from;
  uint16_t el = points[ch][seg].dt_ms, loops = c.loops_left;  // the boundary tick: no tick left over
  bool more = next_segment(p, ch, seg, from, el, loops);
  p.next_from = from;
  p.next_from_c = count_of(p, ch, from);
  if (!more) {  // the profile ends there: the next "segment" holds the last point
    nx.seg = from;
    nx.inc = 0;
    nx.left = 0;
    nx.end_c = p.next_from_c;
    nx.loops_left = c.loops_left;
    p.flags |= READY | ENDS;
    return;
  }
  nx.seg = seg;
  nx.end_c = point_count(ch, seg);
  nx.left = points[ch][seg].dt_ms;
  nx.loops_left = loops;
  nx.inc = increment(p.next_from_c, nx.end_c, nx.left);
  p.flags = (uint8_t)((p.flags & ~ENDS) | READY);
}

// A boundary advance() could not take from the prepared segment: moves on (loops restart exactly one profile
// duration later: no drift) from the exact count of the point just reached, with the prepared segment when it
// fits, holding the end point for one tick when it is not ready yet, converting the segment itself after that.
__attribute__((noinline)) void boundary(Play& p, uint8_t ch, uint32_t& sp) {
  const Point* pts = points[ch];
  Seg& c = now(p);
  const Seg& nx = p.s[p.cur ^ 1];
  uint8_t seg = c.seg, from;
  uint16_t el = (uint16_t)(pts[seg].dt_ms - c.left + 1);  // ticks into segment seg, this one included
  uint16_t loops = c.loops_left;
  if (!next_segment(p, ch, seg, from, el, loops)) return finish(p, ch, from, sp);
  bool ready = (p.flags & (READY | ENDS)) == READY && nx.seg == seg && p.next_from == from;
  if (!ready && !(p.flags & HELD)) {  // not prepared yet: hold the end point; the boundary is taken next tick
    p.flags |= HELD;
    c.left = (uint16_t)(c.left - 1);
    sp = (uint32_t)c.end_c << 16;
    return;
  }
  if (ready) {
    uint16_t c0 = p.next_from_c, end = nx.end_c;
    int32_t inc = nx.inc;
    p.cur ^= 1;
    now(p).loops_left = loops;
    enter(p, ch, seg, c0, end, inc, el, sp);
  } else {  // slow path: the main loop has not run for two ticks
    uint16_t c0 = count_of(p, ch, from), end = point_count(ch, seg);
    c.loops_left = loops;
    enter(p, ch, seg, c0, end, increment(c0, end, pts[seg].dt_ms), el, sp);
  }
}

}  // namespace trajectory
