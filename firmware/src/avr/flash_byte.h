// sg_flash_byte on the AVR (core/flash_byte.h includes this): avr-libc's pgm_read_byte, one `lpm` inline.
#pragma once
#include <avr/pgmspace.h>
#include <stdint.h>

// The program-memory byte at p (tables in the low 64 KB, where the linker puts .progmem).
__attribute__((always_inline)) static inline uint8_t sg_flash_byte(const uint8_t* p) { return pgm_read_byte(p); }
