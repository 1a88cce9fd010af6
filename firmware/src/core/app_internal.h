// Core-internal services of app.cpp used by the command handlers (not part of the board-facing API).
#pragma once
#include <stdint.h>

namespace app {
// Re-derives every module's cached values after the settings changed.
void configure_all();
// Worst control-tick duration seen, in CPU cycles (0 when the platform cannot measure).
uint16_t tick_max();
// MCUSR bits given to init().
uint8_t reset_cause();
}  // namespace app
