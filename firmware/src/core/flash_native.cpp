// sg_flash_read for builds without program memory (host g++): tables are ordinary const data.
#include <string.h>

#include "generated/protocol.h"

#ifndef __AVR__
// Copies n bytes of a constant table (weak, so a board layer may provide its own).
__attribute__((weak)) void sg_flash_read(void* dst, const void* src, uint8_t n) { memcpy(dst, src, n); }
#endif
