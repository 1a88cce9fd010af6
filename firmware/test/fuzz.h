// Bounded fuzz of the frame parser (and of the whole core behind it) with random, mutated and intact frames.
#pragma once
#include <stdint.h>

namespace fuzz {
// Runs n frames from seed; prints one JSON line; returns 0 when no unverified frame was acted on, no intact
// frame was lost and nothing crashed.
int run(unsigned long n, unsigned long seed);
}  // namespace fuzz
