// sg_flash_read on AVR: constant tables marked SG_FLASH live in program memory.
#include <avr/pgmspace.h>
#include <stdint.h>

// Copies n bytes from program memory.
void sg_flash_read(void* dst, const void* src, uint8_t n) { memcpy_P(dst, src, n); }
