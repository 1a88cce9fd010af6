/* tick_profile: the simavr harness (host/softgrip/emulator/harness/avr_harness.c, compiled in unchanged) with a
 * PC histogram of the control tick. Every instruction executed while GPIOR0 != 0 (the tick's window, interrupts
 * included) adds its cycles to its program address; the tick with the most cycles is also kept instruction by
 * instruction. SIGUSR1 writes both to $SG_PROFILE_OUT.<n> (n = 0, 1, ...) and starts over.
 * Not part of the test run: firmware/tools/tick_profile.py drives it (see firmware/tools/README.md).
 *   cc -O2 -std=gnu11 -o build/tick-profile firmware/tools/tick_profile.c \
 *      -Ihost/softgrip/emulator/harness $(pkg-config --cflags --libs simavr)
 */
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "sim_avr.h"

static int profiled_avr_run(avr_t *a);
#define avr_run profiled_avr_run
#include "avr_harness.c"
#undef avr_run

#define FLASH_WORDS (256u * 1024u / 2u)
#define TRACE_MAX 65536u

static uint64_t hist[FLASH_WORDS];  /* cycles per instruction word address, all ticks since the last dump */
static uint64_t hist_ticks;
static uint32_t cur_pc[TRACE_MAX], cur_cyc[TRACE_MAX], cur_n;  /* the tick running now */
static uint32_t worst_pc[TRACE_MAX], worst_cyc[TRACE_MAX], worst_n;
static uint64_t cur_total, worst_total;
static volatile sig_atomic_t dump_requested;
static unsigned dump_index;

// SIGUSR1: dump at the next instruction.
static void on_usr1(int sig) { (void)sig; dump_requested = 1; }

// Writes the histogram and the worst tick to $SG_PROFILE_OUT.<n>, then clears both.
static void dump(void) {
	const char *base = getenv("SG_PROFILE_OUT");
	char name[4096];
	snprintf(name, sizeof name, "%s.%u", base ? base : "tick-profile", dump_index++);
	char tmp[4200];
	snprintf(tmp, sizeof tmp, "%s.tmp", name);
	FILE *f = fopen(tmp, "w");
	if (f) {
		fprintf(f, "ticks %llu\n", (unsigned long long)hist_ticks);
		for (uint32_t i = 0; i < FLASH_WORDS; i++)
			if (hist[i]) fprintf(f, "h %x %llu\n", i * 2, (unsigned long long)hist[i]);
		fprintf(f, "worst %llu\n", (unsigned long long)worst_total);
		for (uint32_t i = 0; i < worst_n; i++) fprintf(f, "w %x %u\n", worst_pc[i] * 2, worst_cyc[i]);
		fclose(f);
		rename(tmp, name);
	}
	memset(hist, 0, sizeof hist);
	hist_ticks = 0;
	worst_n = 0;
	worst_total = 0;
}

// One simavr step with the instruction's cycles booked to its address while the tick marker is set.
static void profiled_step(avr_t *a) {
	if (dump_requested) { dump_requested = 0; dump(); }
	avr_flashaddr_t pc = a->pc;
	avr_cycle_count_t c0 = a->cycle;
	int was = a->data[A_GPIOR0] != 0;
	avr_callback_run_raw(a);
	int is = a->data[A_GPIOR0] != 0;
	if (was) {
		uint32_t n = (uint32_t)(a->cycle - c0), w = (uint32_t)(pc >> 1) % FLASH_WORDS;
		hist[w] += n;
		cur_total += n;
		if (cur_n < TRACE_MAX) { cur_pc[cur_n] = w; cur_cyc[cur_n] = n; cur_n++; }
		if (!is) {
			hist_ticks++;
			if (cur_total > worst_total) {
				worst_total = cur_total;
				worst_n = cur_n;
				memcpy(worst_pc, cur_pc, cur_n * sizeof cur_pc[0]);
				memcpy(worst_cyc, cur_cyc, cur_n * sizeof cur_cyc[0]);
			}
		}
	}
	if (!was && is) { cur_n = 0; cur_total = 0; }
}

// avr_run with the profiling step installed (first call) and SIGUSR1 armed.
static int profiled_avr_run(avr_t *a) {
	if (a->run != profiled_step) {
		a->run = profiled_step;
		signal(SIGUSR1, on_usr1);
	}
	return avr_run(a);
}
