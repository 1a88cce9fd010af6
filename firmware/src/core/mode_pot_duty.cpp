// POT_DUTY: open-loop duty from the channel's potentiometer (A8 + channel), the seed paper's manual mode.
#include "modes.h"
#include "sensors.h"

namespace channel {

// The duty the potentiometer is set to.
static void pot_duty_update(State& s, uint16_t, uint8_t) { s.pid.out = (int16_t)sensors::pot_duty(s.ch); }

// pot_duty: enter, configure, update, setpoint_q8, selectable, select, flags (modes.h).
extern const ModeOps POT_DUTY_MODE SG_FLASH = {
    no_op, no_op, pot_duty_update, no_setpoint, nullptr, nullptr, OPEN_LOOP};

}  // namespace channel
