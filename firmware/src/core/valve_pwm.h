// Software PWM of one solenoid coil at the tick rate: configurable period, minimum on/off pulse,
// optional hit-and-hold (full drive for hit_time after switching on, then a hold duty chopped at the tick rate).
#pragma once
#include <stdint.h>

#include "config.h"
#include "mul16.h"

namespace valve {

constexpr uint16_t DUTY_FULL = 10000;  // duty units: 0..10000 = 0..100 %

// Shared timing, derived from the settings.
struct Timing {
  uint16_t period;      // ticks per PWM period
  uint16_t min_pulse;   // shortest on or off time, ticks
  uint16_t hit;         // hit-and-hold: full-drive ticks after switching on (0 = off)
  uint16_t hold_q;      // hold duty, 0..256 (256 = full drive)
  uint16_t scale;       // period * 65536 / DUTY_FULL (<= 6554): on-ticks = duty * scale >> 16, no division
  // The same, as the drivers' byte compares use them (derive()): a coil's tick counter never passes 127.
  uint8_t min8;         // min_pulse, at most 255
  uint8_t hit8;         // hit, at most 255
  uint8_t hold8;        // hold_q while the hold duty is chopped (hit > 0 and hold_q < 256), else 0
  uint16_t stagger;     // period / CHANNELS: ticks from one channel's period start to the next channel's
};

// Fills in t's byte fields and the stagger from the others.
inline void derive(Timing& t) {
  t.min8 = (uint8_t)(t.min_pulse > 255 ? 255 : t.min_pulse);
  t.hit8 = (uint8_t)(t.hit > 255 ? 255 : t.hit);
  t.hold8 = (uint8_t)(t.hit != 0 && t.hold_q < 256 ? t.hold_q : 0);
  t.stagger = (uint16_t)(t.period / cfg::CHANNELS);
}

// Recomputes the timing from the settings.
void configure();
// Current timing.
const Timing& timing();
// Restarts the shared PWM phase (the channels' periods are staggered from it: channel::phase_before).
void reset_phase();
// Called once per tick before the drivers step: wraps the shared phase at the period.
inline void begin_tick();
// Called once per tick after the drivers stepped: advances the shared phase.
inline void end_tick();

namespace detail {
extern Timing t;        // shared timing (valve_pwm.cpp)
extern uint16_t phase;  // position in the PWM period of the last channel (the others lag it by stagger each)
}  // namespace detail

// On-ticks for duty from the configured timing: duty * period / DUTY_FULL as a multiply and a shift, rounded so
// no pulse is shorter than min_pulse (what the tick uses; inline: no call in the drivers).
__attribute__((always_inline)) inline uint16_t on_ticks_fast(uint16_t duty) {
  const Timing& t = detail::t;
  if (duty > DUTY_FULL) duty = DUTY_FULL;
  uint16_t on = (uint16_t)((mul16::uu(duty, t.scale) + 0x8000u) >> 16);
  uint16_t min_pulse = t.min_pulse, period = t.period;
  if (on > period) on = period;
  if (on > 0 && on < min_pulse) on = (on * 2 >= min_pulse) ? min_pulse : 0;
  uint16_t off = (uint16_t)(period - on);
  if (off > 0 && off < min_pulse) on = (off * 2 >= min_pulse) ? (uint16_t)(period - min_pulse) : period;
  return on;
}

// State machine of one coil.
class Driver {
 public:
  // Coil off.
  void reset();
  // One tick with the demanded energised fraction duty (0..DUTY_FULL) at position ph of the coil's PWM period,
  // after the period's on-time is latched; returns the coil drive (a tick is latch at the period start, then
  // this: channel::step).
  inline bool advance(uint16_t duty, uint16_t ph);
  // Latches the on-time of the period starting now.
  void latch(uint16_t duty);
  // True while the valve is (logically) open, regardless of hit-and-hold chopping.
  bool open() const { return on_; }

 private:
  uint16_t on_ticks_;   // on-time of the current period
  uint8_t hold_acc_;    // hold-duty accumulator (sigma-delta, 0..255)
  uint8_t since_;       // ticks since the last transition (saturates at 127 > min_pulse, hit)
  bool on_;
};

// The coil state machine for one tick: 0 and full duty act at once, anything else follows the latched on-time;
// no transition before min_pulse ticks; hit-and-hold chops the hold duty by a first-order sigma-delta.
inline bool Driver::advance(uint16_t duty, uint16_t ph) {
  const Timing& t = detail::t;
  bool want = duty == 0 ? false : duty >= DUTY_FULL ? true : ph < on_ticks_;
  uint8_t since = since_;
  if (want != on_ && since >= t.min_pulse) {
    on_ = want;
    since = 0;
    hold_acc_ = 0;
  }
  if (since != 0x7F) ++since;
  since_ = since;
  if (!on_) return false;
  if (t.hit == 0 || since <= t.hit || t.hold_q >= 256) return true;
  uint16_t acc = (uint16_t)(hold_acc_ + t.hold_q);  // drive fraction = hold_q / 256
  hold_acc_ = (uint8_t)acc;
  return acc >= 256;
}

// On-ticks for duty within a period of `period` ticks, rounded so no pulse is shorter than min_pulse.
uint16_t on_ticks_for(uint16_t duty, uint16_t period, uint16_t min_pulse);

// Wraps the shared phase at the period (the period may have just been shortened).
inline void begin_tick() {
  if (detail::phase >= detail::t.period) detail::phase = 0;
}
// Advances the shared phase.
inline void end_tick() { ++detail::phase; }

}  // namespace valve
