// Stack painting: before main() runs, every byte between the end of the static data (__heap_start: no heap is
// used) and the stack pointer is set to STACK_PAINT, so the deepest the stack has reached is the lowest address
// that no longer holds it (firmware/tools/stack_watch.c reads it in simavr; the bench prints the margin).
#include <avr/io.h>

extern "C" void sg_paint_stack(void) __attribute__((naked, used, section(".init5")));
// Runs from .init5 (after .bss is cleared, with nothing on the stack yet): fills [__heap_start, SP) with the
// paint. Assembly: a naked .init function has no frame, so a C loop could not be trusted not to use the stack.
extern "C" void sg_paint_stack(void) {
  asm volatile(
      "ldi r30, lo8(__heap_start)\n\t"
      "ldi r31, hi8(__heap_start)\n\t"
      "in r26, __SP_L__\n\t"
      "in r27, __SP_H__\n\t"
      "ldi r24, 0xC5\n\t"  // STACK_PAINT
      "1: cp r30, r26\n\t"
      "cpc r31, r27\n\t"
      "brsh 2f\n\t"
      "st Z+, r24\n\t"
      "rjmp 1b\n\t"
      "2:\n\t" ::: "r24", "r26", "r27", "r30", "r31", "memory");
}
