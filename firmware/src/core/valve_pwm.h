// Software PWM of one solenoid coil at the tick rate: configurable period, minimum on/off pulse,
// optional hit-and-hold (full drive for hit_time after switching on, then a hold duty chopped at the tick rate).
#pragma once
#include <stdint.h>

namespace valve {

constexpr uint16_t DUTY_FULL = 10000;  // duty units: 0..10000 = 0..100 %

// Shared timing, derived from the settings.
struct Timing {
  uint16_t period;      // ticks per PWM period
  uint16_t min_pulse;   // shortest on or off time, ticks
  uint16_t hit;         // hit-and-hold: full-drive ticks after switching on (0 = off)
  uint16_t hold_q;      // hold duty, 0..256 (256 = full drive)
  uint16_t scale;       // period * 65536 / DUTY_FULL (<= 6554): on-ticks = duty * scale >> 16, no division
};

// Recomputes the timing from the settings.
void configure();
// Current timing.
const Timing& timing();
// Restarts the shared PWM period (every coil's period starts on the same tick).
void reset_phase();
// Called once per tick before the drivers step: wraps the shared phase at the period.
inline void begin_tick();
// Called once per tick after the drivers stepped: advances the shared phase.
inline void end_tick();

namespace detail {
extern Timing t;        // shared timing (valve_pwm.cpp)
extern uint16_t phase;  // position in the PWM period, shared by every coil
}  // namespace detail

// On-ticks for duty from the configured timing, with a multiply instead of a division (what the tick uses).
uint16_t on_ticks_fast(uint16_t duty);

// State machine of one coil.
class Driver {
 public:
  // Coil off.
  void reset();
  // Advances one tick with the demanded energised fraction duty (0..DUTY_FULL); returns the coil drive.
  __attribute__((always_inline)) inline bool step(uint16_t duty);
  // True while the valve is (logically) open, regardless of hit-and-hold chopping.
  bool open() const { return on_; }

 private:
  uint16_t on_ticks_;   // on-time of the current period
  uint8_t hold_acc_;    // hold-duty accumulator (sigma-delta, 0..255)
  uint8_t since_ : 7;   // ticks since the last transition (saturates at 127 > min_pulse, hit)
  uint8_t on_ : 1;
};

// Advances one tick; returns the coil drive. Inline: it runs for every coil every tick.
inline bool Driver::step(uint16_t duty) {
  const Timing& t = detail::t;
  const uint16_t ph = detail::phase;
  if (ph == 0) on_ticks_ = duty == 0 ? 0 : on_ticks_fast(duty);
  bool want = duty == 0 ? false : duty >= DUTY_FULL ? true : ph < on_ticks_;  // 0 and full act at once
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
  uint16_t acc = (uint16_t)(hold_acc_ + t.hold_q);  // first-order sigma-delta: drive fraction = hold_q / 256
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
