// VENT: every coil off (the 3/2 supply valve connects the finger to exhaust; a 2/2 exhaust valve stands open).
#include "channel.h"
#include "modes.h"
#include "sensors.h"

namespace channel {

// Output 0.
static void vent_enter(State& s) { s.pid.out = 0; }

// Output 0 (also after a fault forced the mode).
static void vent_update(State& s, uint16_t, uint8_t) { s.pid.out = 0; }

// vent: enter, configure, update, setpoint_q8, selectable, select, flags (modes.h).
extern const ModeOps VENT_MODE SG_FLASH = {
    vent_enter, no_op, vent_update, no_setpoint, nullptr, nullptr, VENTED};

}  // namespace channel
