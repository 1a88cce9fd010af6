/* The plant inside a harness for the batched lockstep command 'L': see plant_loop.h. Valid C and C++ (the native
 * harness compiles it with g++). */
#include "plant_loop.h"

#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lockstep.h"

#define PL_F_CPU 16000000.0
#define PL_SUPPLY_ADC 4          /* A4: the optional supply-pressure sensor (driver.py SUPPLY_ADC) */
#define PL_ADC_UNIT_V 100e-6     /* one 'V' unit (driver and lockstep.py: ADC_UNIT_V) */

typedef void (*step_bits_fn)(int, double, unsigned, int, double, const double *, const double *, const double *,
                             double *, double *);
typedef void (*sense_fn)(int, const double *, const double *, const double *, const double *, double, double,
                         double, const double *, int, double *);

int pl_running;

static step_bits_fn k_step;
static sense_fn k_sense;
static int n, channels, pairs, supply, all_rows, nstate, nglobal;
static unsigned all_bits, valve_bits, exhaust_bits;
static double pump, vcc, v_min, v_max;
static double *buf;              /* GP | P | T | S | GS | sens | z | rows, one allocation */
static size_t buf_cap;
static double *gp, *pp, *tt, *ss, *gs, *sens, *zz, *rows, *out;   /* rows: every step's [cycle, sensor row] */
static uint32_t nsteps;
static uint64_t t_plant;         /* the cycle the plant has reached */

// Exits with a one-line message on stderr (the Python side reports the last stderr line).
static void fail(const char *what, const char *detail) {
	fprintf(stderr, "softgrip harness: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
	exit(2);
}

// Loads the plant kernel's shared library ('K').
void pl_load(pl_read_fn rd) {
	uint8_t len[2];
	char path[4097];
	rd(len, 2);
	size_t k = (size_t)len[0] | (size_t)len[1] << 8;
	if (k >= sizeof path) fail("plant kernel path too long", NULL);
	rd(path, k);
	path[k] = 0;
	void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
	if (!lib) fail("cannot load the plant kernel", dlerror());
	k_step = (step_bits_fn)dlsym(lib, "sg_step_bits");
	k_sense = (sense_fn)dlsym(lib, "sg_sense");
	if (!k_step || !k_sense) fail("the plant kernel lacks sg_step_bits/sg_sense", path);
}

// Reads a little-endian integer of `bytes` bytes.
static uint32_t rd_le(pl_read_fn rd, int bytes) {
	uint8_t b[4];
	uint32_t v = 0;
	rd(b, (size_t)bytes);
	for (int i = bytes - 1; i >= 0; i--) v = v << 8 | b[i];
	return v;
}

// Reads a batch's arguments ('L') into one allocation and starts it at `cycle`.
uint32_t pl_begin(pl_read_fn rd, uint64_t cycle, uint32_t *step_cycles) {
	uint32_t steps = rd_le(rd, 4);
	*step_cycles = rd_le(rd, 4);
	uint8_t h[6];
	rd(h, sizeof h);
	n = h[0]; channels = h[1]; pairs = h[2] & 1; supply = (h[2] >> 1) & 1; all_rows = (h[2] >> 2) & 1;
	valve_bits = h[3]; exhaust_bits = h[4];
	size_t ngp = rd_le(rd, 2), np = rd_le(rd, 2), ntable = rd_le(rd, 2);
	nstate = (int)rd_le(rd, 2); nglobal = (int)rd_le(rd, 2);
	double head[4];
	rd(head, sizeof head);
	pump = head[0]; vcc = head[1]; v_min = head[2]; v_max = head[3];
	if (!k_step) fail("batch before the plant kernel was loaded ('K')", NULL);
	if (n < 1 || n > 8) fail("batch with a bad channel count", NULL);
	if (steps == 0) fail("batch of no steps", NULL);
	all_bits = (1u << n) - 1u;
	size_t sizes[7] = { ngp, n * np, n * ntable, (size_t)n * nstate, (size_t)nglobal, 3u * n,
		(size_t)steps * (n + 1) };
	size_t row = 3u * n + 3, total = (all_rows ? steps : 1u) * row;
	for (int i = 0; i < 7; i++) total += sizes[i];
	if (total > buf_cap) {
		buf = (double *)realloc(buf, total * sizeof *buf);
		if (!buf) fail("out of memory for a batch", NULL);
		buf_cap = total;
	}
	double **parts[7] = { &gp, &pp, &tt, &ss, &gs, &sens, &zz };
	double *p = buf;
	for (int i = 0; i < 7; i++) {
		*parts[i] = p;
		rd(p, sizes[i] * sizeof *p);
		p += sizes[i];
	}
	rows = p;
	nsteps = steps;
	t_plant = cycle;
	pl_running = 1;
	return steps;
}

// Moves the plant to `cycle` with the outputs held (the kernel's exhaust flag is "exhaust path open": the coil
// seals the finger when energised, so a released coil is an open exhaust).
static void plant_to(uint64_t cycle) {
	if (cycle <= t_plant) return;
	int exh = pairs ? (int)(~exhaust_bits & all_bits) : -1;
	k_step(n, (double)(cycle - t_plant) / PL_F_CPU, valve_bits, exh, pump, gp, pp, tt, ss, gs);
	t_plant = cycle;
}

// Moves the plant to an output edge, then applies the edge.
void pl_edge(uint64_t cycle, char kind, uint32_t value) {
	plant_to(cycle);
	if (kind == 'A') valve_bits = value & all_bits;
	else if (kind == 'C') exhaust_bits = value & all_bits;
	else if (kind == 'M') pump = value / 65535.0;
}

// 100 uV units of a voltage, rounded half to even as the Python driver's round() does.
static uint32_t units(double volts) {
	double u = nearbyint(volts / PL_ADC_UNIT_V);
	return u > 0 ? (uint32_t)u : 0u;
}

// Moves the plant to the end of step `index`, reads its sensors with that step's noise and feeds the ADC.
void pl_end_step(uint64_t cycle, uint32_t index, pl_analog_fn analog) {
	plant_to(cycle);
	double *row = rows + (all_rows ? (size_t)index * (3u * n + 3) : 0u);
	row[0] = (double)cycle;
	out = row + 1;
	k_sense(n, gp, ss, gs, sens, vcc, v_min, v_max, zz + (size_t)index * (n + 1), supply, out);
	int fed = channels < n ? channels : n;
	for (int c = 0; c < fed; c++) analog((uint8_t)c, units(out[c]));
	if (!isnan(out[3 * n + 1]) && channels <= PL_SUPPLY_ADC) analog(PL_SUPPLY_ADC, units(out[3 * n + 1]));
}

// Ends the batch: 'Y' with S, GS and the last step's [cycle, sensor row] (every step's with flag 4).
void pl_finish(pl_put_fn put) {
	pl_running = 0;
	uint8_t op = 'Y';
	put(&op, 1);
	put(ss, (size_t)n * nstate * sizeof *ss);
	put(gs, (size_t)nglobal * sizeof *gs);
	put(rows, (all_rows ? nsteps : 1u) * (3u * n + 3) * sizeof *rows);
}
