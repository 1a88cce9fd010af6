// The core's entry API: the AVR main and the native shim call only these (plus what platform.h declares).
#pragma once
#include <stdint.h>

namespace app {
void init(uint8_t reset_cause);  // boot: safe state (all valves venting, pump off), load settings, reset cause = MCUSR bits
void tick();                     // the 1 kHz tick (called when the tick timer has fired)
void poll();                     // main-loop work: drain UART rx, parse frames, send replies and telemetry
bool has_work();                 // true when poll() has something to do besides the work a tick leaves it
}
