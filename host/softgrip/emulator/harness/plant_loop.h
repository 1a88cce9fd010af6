/* The plant inside a harness: the batched lockstep command 'L' (lockstep.h) runs many steps in one pipe round trip,
 * stepping the plant kernel (host/softgrip/plant/kernel.c, loaded with dlopen from the very shared library the
 * Python plant uses, so both give the same numbers) between the MCU's own output edges, as the Python driver
 * (host/softgrip/emulator/driver.py) does step by step. The harness calls pl_edge for every output edge it emits,
 * and pl_end_step after each step's cycles. The plant arrays are opaque doubles here: their layout is the
 * kernel's and Python's (host/softgrip/plant/layout.py), and the sizes come with each batch. */
#ifndef SOFTGRIP_PLANT_LOOP_H
#define SOFTGRIP_PLANT_LOOP_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef void (*pl_read_fn)(void *dst, size_t n);              /* reads exactly n command bytes */
typedef void (*pl_put_fn)(const void *src, size_t n);         /* appends n bytes to the harness output */
typedef void (*pl_analog_fn)(uint8_t index, uint32_t units);  /* sets an analog input, 100 uV units */

extern int pl_running;   /* nonzero while a batch runs: the harness then reports its edges to pl_edge */

/* 'K': loads the plant kernel library (path of u16 n bytes read by `rd`). A library that cannot be loaded ends the
 * harness with a one-line message on stderr, as every error here does. */
void pl_load(pl_read_fn rd);
/* 'L': reads a batch's arguments (after the opcode) and starts it at `cycle`; returns its step count (>= 1). */
uint32_t pl_begin(pl_read_fn rd, uint64_t cycle, uint32_t *step_cycles);
/* An output edge at `cycle`: the plant moves up to it with the old outputs, then takes the new one. */
void pl_edge(uint64_t cycle, char kind, uint32_t value);
/* Ends step `index` at `cycle`: the plant moves up to it, its sensors are read with that step's noise and fed. */
void pl_end_step(uint64_t cycle, uint32_t index, pl_analog_fn analog);
/* Ends the batch: appends 'Y' with the plant state and the last step's cycle and sensor reading (every step's when
 * the batch asked for all rows). */
void pl_finish(pl_put_fn put);

#ifdef __cplusplus
}
#endif

#endif
