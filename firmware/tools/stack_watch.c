/* stack_watch: the simavr harness (host/softgrip/emulator/harness/avr_harness.c, compiled in unchanged) that reads
 * the stack's high-water mark from the painted RAM: the firmware fills [__heap_start, SP) with 0xC5 at boot
 * (firmware/src/avr/stack_paint.cpp); the lowest address at or above $SG_STACK_FROM (hex: __heap_start) that no
 * longer holds the paint is the deepest the stack reached. Read before every reset (of a board that ran for more
 * than 10 ms: painting is over) and at shutdown, the lowest kept, and written as "low <hex address>" to $SG_STACK_OUT. The firmware bench (softgrip.bench.firmware) runs
 * its tick scenarios in it.
 *   cc -O2 -std=gnu11 -o build/stack-watch firmware/tools/stack_watch.c \
 *      -Ihost/softgrip/emulator/harness $(pkg-config --cflags --libs simavr)
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "sim_avr.h"

static void watched_reset(avr_t *a);
static void watched_terminate(avr_t *a);
#define avr_reset watched_reset
#define avr_terminate watched_terminate
#include "avr_harness.c"
#undef avr_reset
#undef avr_terminate

#define STACK_PAINT 0xC5
static uint32_t lowest = 0xFFFFFFFFu;

// Reads the lowest unpainted address of board a (from $SG_STACK_FROM up to RAMEND) into lowest, unless the board
// has run too briefly since its reset to have finished painting (~6 cycles a byte: under 3 ms).
static void read_mark(avr_t *a) {
	const char *from = getenv("SG_STACK_FROM");
	if (!from || !a->data || a->cycle < 16000000u / 100u) return;
	uint32_t p = (uint32_t)strtoul(from, NULL, 16);
	while (p <= a->ramend && a->data[p] == STACK_PAINT) p++;
	if (p < lowest) lowest = p;
}

// avr_reset after reading the mark (the firmware paints again at boot).
static void watched_reset(avr_t *a) {
	read_mark(a);
	avr_reset(a);
}

// avr_terminate after reading the mark and writing the lowest to $SG_STACK_OUT.
static void watched_terminate(avr_t *a) {
	read_mark(a);
	const char *out = getenv("SG_STACK_OUT");
	FILE *f = out ? fopen(out, "w") : NULL;
	if (f) {
		fprintf(f, "low %x\nramend %x\n", lowest, (unsigned)a->ramend);
		fclose(f);
	}
	avr_terminate(a);
}
