/* Runner of kernel_check: loads an AVR program in simavr, runs it to its done flag (GPIOR0 = 0xA5) and prints its
 * mismatch count (GPIOR1). With --uart (uart_check_avr.cpp) it also sends the xorshift32 sequence on UART0, one
 * byte per 640 cycles (250000 Bd), and compares what the program echoes with it.
 * Exit status 0 only when every case matched. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_io.h"

#define ECHO 4000            /* as uart_check_avr.cpp */
#define BURST 100
#define CYCLES_PER_BYTE 640

static uint32_t rng = 0x2545F491UL;
static avr_irq_t *in_irq;
static avr_uart_t *uart0;
static int sent;
static uint8_t echo[ECHO];
static int echoed, extra;

// The next byte of the sequence (as uart_check_avr.cpp computes it).
static uint8_t next_byte(void) {
	rng ^= rng << 13;
	rng ^= rng >> 17;
	rng ^= rng << 5;
	return (uint8_t)rng;
}

// Sends one byte of the sequence per byte time until all are sent.
static avr_cycle_count_t pump(avr_t *avr, avr_cycle_count_t when, void *param) {
	(void)avr; (void)param;
	if (sent >= ECHO + BURST) return 0;
	uart0->cycles_per_byte = CYCLES_PER_BYTE;  /* simavr 1.6 derives it wrongly from U2X (as the harness notes) */
	avr_raise_irq(in_irq, next_byte());
	sent++;
	return when + CYCLES_PER_BYTE;
}

// Keeps every byte the program transmits.
static void on_out(struct avr_irq_t *irq, uint32_t value, void *param) {
	(void)irq; (void)param;
	if (echoed < ECHO) echo[echoed++] = (uint8_t)value;
	else extra++;
}

// Connects the byte source and the echo collector to UART0; returns 0 when there is no UART0.
static int attach_uart(avr_t *avr) {
	uint32_t flags = 0;
	avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
	flags &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
	avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
	for (avr_io_t *p = avr->io_port; p; p = p->next)
		if (p->kind && !strcmp(p->kind, "uart") && ((avr_uart_t *)p)->name == '0') uart0 = (avr_uart_t *)p;
	if (!uart0) return 0;
	in_irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_out, NULL);
	avr_cycle_timer_register(avr, 20000, pump, NULL);  /* after the program's start-up */
	return 1;
}

// Mismatches between the echo and the sequence (missing or extra bytes count too).
static unsigned echo_mismatches(void) {
	rng = 0x2545F491UL;
	unsigned bad = (unsigned)(ECHO - echoed) + (unsigned)extra;
	for (int i = 0; i < echoed; i++) bad += echo[i] != next_byte();
	return bad;
}

// Runs the program given on the command line to its done flag and prints the mismatch count.
int main(int argc, char **argv) {
	int uart = argc == 3 && !strcmp(argv[2], "--uart");
	if (argc != 2 && !uart) { fprintf(stderr, "usage: kernel_check_run PROGRAM.elf [--uart]\n"); return 2; }
	elf_firmware_t fw;
	memset(&fw, 0, sizeof fw);
	if (elf_read_firmware(argv[1], &fw)) { fprintf(stderr, "cannot read %s\n", argv[1]); return 2; }
	avr_t *avr = avr_make_mcu_by_name("atmega2560");
	if (!avr) return 2;
	avr_init(avr);
	avr->log = LOG_ERROR;
	avr_load_firmware(avr, &fw);
	avr->frequency = 16000000;
	if (uart && !attach_uart(avr)) { fprintf(stderr, "no UART0 in this core\n"); return 2; }
	while (avr->data[0x3E] != 0xA5) {  /* GPIOR0 */
		int st = avr_run(avr);
		if (st == cpu_Done || st == cpu_Crashed || avr->cycle > 4000000000ULL) {
			fprintf(stderr, "cpu stopped (%d) after %llu cycles\n", st, (unsigned long long)avr->cycle);
			return 2;
		}
	}
	unsigned bad = avr->data[0x4A];  /* GPIOR1: the program's own count */
	if (!uart) {
		printf("kernel_check: %u mismatching cases (of 100000 operand pairs x 3 multiplies) after %llu cycles\n", bad,
		       (unsigned long long)avr->cycle);
		return bad ? 1 : 0;
	}
	unsigned bad_echo = echo_mismatches();
	printf("uart_check: %u mismatching cases (%u in the program: %d bytes echoed, a %d-byte burst into the full "
	       "ring; %u in the echo) after %llu cycles\n", bad + bad_echo, bad, ECHO, BURST, bad_echo,
	       (unsigned long long)avr->cycle);
	return bad + bad_echo ? 1 : 0;
}
