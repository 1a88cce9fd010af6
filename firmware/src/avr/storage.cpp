// Settings storage in the on-chip EEPROM (4 KB). Writes use eeprom_update_*, so unchanged bytes are not rewritten.
#include <avr/eeprom.h>
#include <stdint.h>

#include "core/platform.h"

namespace platform {

// Reads n bytes at addr.
void storage_read(uint16_t addr, uint8_t* dst, uint16_t n) {
  eeprom_read_block(dst, (const void*)(uintptr_t)addr, n);
}

// Writes n bytes at addr (the core writes one byte at a time, 4 ms apart, so this never waits).
void storage_write(uint16_t addr, const uint8_t* src, uint16_t n) {
  eeprom_update_block(src, (void*)(uintptr_t)addr, n);
}

}  // namespace platform
