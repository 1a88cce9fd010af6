#include "systick.h"

namespace systick {

static uint32_t count;

// Ticks since boot.
uint32_t ticks() { return count; }
// Restarts the count at 0.
void reset() { count = 0; }
// Advances by one tick.
void advance() { ++count; }

}  // namespace systick
