// DUTY: open-loop valve duty commanded by the host (SET_DUTY), held in the controller's output.
#include "channel.h"
#include "generated/protocol.h"
#include "modes.h"

namespace channel {

// Open-loop duty 0..10000.
void set_duty(uint8_t ch, uint16_t duty) {
  set_mode(ch, proto::Mode::DUTY);
  state(ch).pid.out = (int16_t)duty;
}

// The output holds the commanded duty.
static void duty_update(State&, uint16_t, uint8_t) {}

// duty: enter, configure, update, setpoint_q8, selectable, select, flags (modes.h).
extern const ModeOps DUTY_MODE SG_FLASH = {
    no_op, no_op, duty_update, no_setpoint, nullptr, nullptr, OPEN_LOOP};

}  // namespace channel
