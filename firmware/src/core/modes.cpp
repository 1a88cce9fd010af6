#include "modes.h"

#include "generated/protocol.h"

namespace channel {

// The modes by proto::Mode number: one line registers one.
static const ModeOps* const MODES[] SG_FLASH = {
    &VENT_MODE,        // Mode::VENT
    &DUTY_MODE,        // Mode::DUTY
    &BANGBANG_MODE,    // Mode::BANGBANG
    &PID_MODE,         // Mode::PID
    &TRAJECTORY_MODE,  // Mode::TRAJECTORY
    &POT_DUTY_MODE,    // Mode::POT_DUTY
};
const uint8_t MODE_COUNT = sizeof MODES / sizeof MODES[0];
static_assert(sizeof MODES / sizeof MODES[0] == proto::Mode::POT_DUTY + 1, "one descriptor per schema mode");

// The descriptor of mode number m (a copy from flash).
ModeOps mode_of(uint8_t m) {
  const ModeOps* p;
  sg_flash_read(&p, &MODES[m], sizeof p);
  ModeOps d;
  sg_flash_read(&d, p, sizeof d);
  return d;
}

// Nothing to do.
void no_op(State&) {}

// No setpoint to report.
int32_t no_setpoint(const State&) { return 0; }

}  // namespace channel
