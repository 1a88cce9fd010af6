#include "trajectory.h"

namespace trajectory {

using proto::Status::OK;

struct Point {
  uint16_t dt_ms;  // time from the previous point (point 0: from the start)
  int16_t p;       // pressure / PA_PER_LSB
};

struct Play {
  uint32_t loop_start;  // tick the current loop started
  uint32_t seg_t0;      // ms from loop start to the start of segment `seg`
  int32_t seg_p0;       // Pa at the start of segment `seg`
  uint16_t loops;       // 0 = forever
  uint16_t loop_no;     // loops completed
  uint8_t seg;          // index of the point being approached
  bool done;
};

static Point points[cfg::CHANNELS][POINTS];
static uint8_t n[cfg::CHANNELS];
static Play play[cfg::CHANNELS];

// Absolute time (ms from start) of channel ch's last point.
static uint32_t last_time(uint8_t ch) {
  uint32_t t = 0;
  for (uint8_t i = 0; i < n[ch]; ++i) t += points[ch][i].dt_ms;
  return t;
}

// Forgets every channel's points and stops playback.
void reset_all() {
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) clear(c);
}

// Forgets channel ch's points.
void clear(uint8_t ch) {
  n[ch] = 0;
  play[ch].done = true;
}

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

// Starts channel ch's profile.
void start(uint8_t ch, uint32_t now, float start_pa, uint16_t loops) {
  Play& s = play[ch];
  s.loop_start = now;
  s.seg_t0 = 0;
  s.seg_p0 = (int32_t)start_pa;
  s.loops = loops;
  s.loop_no = 0;
  s.seg = 0;
  s.done = false;
}

// Pressure of point i of channel ch in Pa.
static int32_t pa(uint8_t ch, uint8_t i) { return (int32_t)points[ch][i].p * PA_PER_LSB; }

// Setpoint of channel ch at tick now.
float evaluate(uint8_t ch, uint32_t now) {
  Play& s = play[ch];
  uint8_t last = (uint8_t)(n[ch] - 1);
  if (s.done || n[ch] == 0) return n[ch] ? (float)pa(ch, last) : 0.0f;
  uint32_t t = now - s.loop_start;
  for (;;) {
    while (s.seg < n[ch] && t >= s.seg_t0 + points[ch][s.seg].dt_ms) {
      s.seg_t0 += points[ch][s.seg].dt_ms;
      s.seg_p0 = pa(ch, s.seg);
      ++s.seg;
    }
    if (s.seg < n[ch]) break;
    ++s.loop_no;
    if (s.loops != 0 && s.loop_no >= s.loops) {
      s.done = true;
      return (float)pa(ch, last);
    }
    // Next loop starts exactly one profile duration after the previous one: no drift.
    s.loop_start += s.seg_t0;
    t -= s.seg_t0;
    s.seg_t0 = 0;
    s.seg = 0;
  }
  const Point& b = points[ch][s.seg];
  int32_t dp = pa(ch, s.seg) - s.seg_p0;
  int32_t dt = (int32_t)(t - s.seg_t0);
  return (float)s.seg_p0 + (float)dp * (float)dt / (float)b.dt_ms;
}

// True when channel ch finished its last loop.
bool finished(uint8_t ch) { return play[ch].done; }

}  // namespace trajectory
