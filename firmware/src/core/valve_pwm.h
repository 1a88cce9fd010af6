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
  uint16_t hold_q;      // hold duty, 0..1024 (1024 = full drive)
  uint16_t scale;       // period * 65536 / DUTY_FULL (<= 6554): on-ticks = duty * scale >> 16, no division
};

// Recomputes the timing from the settings.
void configure();
// Current timing.
const Timing& timing();

// State machine of one coil.
class Driver {
 public:
  // Coil off, period restarted.
  void reset();
  // Advances one tick with the demanded energised fraction duty (0..DUTY_FULL); returns the coil drive.
  bool step(uint16_t duty);
  // True while the valve is (logically) open, regardless of hit-and-hold chopping.
  bool open() const { return on_; }

 private:
  uint16_t phase_;      // position in the PWM period
  uint16_t on_ticks_;   // on-time of the current period
  uint16_t since_;      // ticks since the last transition (saturates)
  uint16_t hold_acc_;   // hold-duty accumulator
  bool on_;
};

// On-ticks for duty within a period of `period` ticks, rounded so no pulse is shorter than min_pulse.
uint16_t on_ticks_for(uint16_t duty, uint16_t period, uint16_t min_pulse);
// The same from the configured timing, with a multiply instead of a division (what the tick uses).
uint16_t on_ticks_fast(uint16_t duty);

}  // namespace valve
