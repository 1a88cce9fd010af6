// Safety supervisor: faults, latching, the host-link watchdog, e-stop, overpressure trip and sensor faults.
// A latched fault (LINK_LOST, ESTOP_INPUT, ESTOP_COMMAND, OVERPRESSURE) vents every channel, stops the pump and
// makes the command layer refuse everything but the commands that must always work; only CLEAR_FAULTS releases it,
// and only once its cause is gone. A sensor fault vents (and blocks) just its channel.
#pragma once
#include <stdint.h>

#include "config.h"

namespace safety {


// Boot state: no faults, no session; info bits from the reset cause and the settings load.
void reset(bool settings_defaulted, uint8_t reset_cause);
// Recomputes trip thresholds and timeouts from the settings.
void configure();
// One tick of supervision with the raw e-stop input.
void tick(bool estop_pressed);
// A verified frame arrived: feeds the link watchdog.
void feed_link(uint32_t now);
// Opens or closes the host session (opening arms the link watchdog).
void set_session(bool open, uint32_t now);
// True while a session is open.
bool session_open();
// Latches fault bit `bit` (a Fault code); latching faults vent everything.
void trip(uint8_t bit);
// Global fault bits.
uint16_t faults();
// True while a latching fault is set.
bool latched();
// Latched channel fault bits of ch (SENSOR_LOW/HIGH, OVERPRESSURE) plus the informational SETPOINT_CLIPPED.
uint8_t channel_faults(uint8_t ch);
// True when channel ch may not leave VENT (its own latched fault).
bool channel_blocked(uint8_t ch);
// Releases every fault if no cause remains; returns a Status (nothing changes on refusal).
uint8_t clear();

}  // namespace safety
