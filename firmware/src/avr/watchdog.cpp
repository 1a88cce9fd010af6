// Reset cause and hardware watchdog. MCUSR is saved and cleared, and the watchdog disabled, in .init3 -- before
// the C runtime clears .bss -- so a watchdog reset cannot loop. Normal operation runs the watchdog in reset mode
// (never the interrupt mode), kicked by every control tick: if the tick stops for 250 ms the chip resets.
#include <avr/io.h>
#include <avr/wdt.h>

#include "avr/board.h"
#include "core/platform.h"

uint8_t sg_mcusr_mirror __attribute__((section(".noinit")));

extern "C" void sg_read_mcusr(void) __attribute__((naked, used, section(".init3")));
// Runs from .init3: saves and clears MCUSR, then turns the watchdog off.
extern "C" void sg_read_mcusr(void) {
  sg_mcusr_mirror = MCUSR;
  MCUSR = 0;
  wdt_disable();
}

namespace board {
// MCUSR as read at boot.
uint8_t reset_cause() { return sg_mcusr_mirror; }
}  // namespace board

namespace platform {
// Feeds the hardware watchdog.
void watchdog_kick() { wdt_reset(); }
}  // namespace platform
