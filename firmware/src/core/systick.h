// The core's time base: control ticks (1 ms) since app::init().
#pragma once
#include <stdint.h>

namespace systick {
// Ticks since boot.
uint32_t ticks();
// Restarts the count at 0.
void reset();
// Advances by one tick (called once per app::tick()).
void advance();
}  // namespace systick
