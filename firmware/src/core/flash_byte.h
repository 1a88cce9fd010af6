// One byte of a constant table marked SG_FLASH, read in place: on the AVR an `lpm` from program memory
// (avr/flash_byte.h, inline), on every other build a plain read. For tables read a byte at a time in a loop, where
// sg_flash_read's call would cost more than the read.
#pragma once
#include <stdint.h>

#if defined(__AVR__)
#include "avr/flash_byte.h"
#else
// The byte at p.
inline uint8_t sg_flash_byte(const uint8_t* p) { return *p; }
#endif
