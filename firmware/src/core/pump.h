// Pump on demand: with a supply sensor, hysteresis between supply_on and supply_off while any channel wants air
// (or did within pump_idle); without one, on while any channel wants air and for pump_idle after. Off on faults.
#pragma once
#include <stdint.h>

namespace pump {

// Pump off, idle timer expired.
void reset();
// Recomputes thresholds and the idle time from the settings.
void configure();
// One tick: decides and writes the pump output.
void tick(bool demand, bool inhibit);
// True while the pump runs.
bool running();

}  // namespace pump
