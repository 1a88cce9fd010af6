/* softgrip-avr-harness: runs an ATmega2560 image in simavr 1.6 at 16 MHz, in lockstep with the Python plant.
 * Speaks the protocol in lockstep.h over stdin/stdout. One process per emulated board.
 *
 *   softgrip-avr-harness FIRMWARE.elf
 *   softgrip-avr-harness --bootloader BOOT.hex [--hex APP.hex]
 *
 * simavr 1.6 gaps handled here (see docs/emulator.md):
 *  - the default UART flags (stdio line printing, poll-sleep) are cleared so binary traffic flows unchanged;
 *  - the sleep callback is replaced: time is paced by Python, never by usleep inside simavr;
 *  - the UART receiver never overruns in simavr: host bytes are delivered at the line rate and dropped
 *    (counted) when the firmware has left its receive FIFO full, as the real USART does;
 *  - the ADC scales by 1023 instead of 1024 and truncates: inputs are pre-scaled so the firmware sees the
 *    datasheet's ideal transfer, round(V * 1024 / Vref);
 *  - ADC8..ADC15 cannot be fed (simavr keeps 8 inputs): they read 0;
 *  - outputs are sampled from PORT/DDR/timer registers whenever the firmware writes one of them, not from
 *    TIMER_IRQ_OUT_PWM (which carries OCR values); the pump's hardware PWM duty is computed from
 *    Timer2's COM2A/WGM/OCR2A registers, not from its 7.8 kHz waveform.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_hex.h"
#include "avr_adc.h"
#include "avr_eeprom.h"
#include "avr_ioport.h"
#include "avr_uart.h"

#include "lockstep.h"
#include "plant_loop.h"

/* Register addresses and the pin map come from the firmware's own headers: avr-libc's ATmega2560 register file
 * with its SFR macros turned into data-space addresses (included after simavr's headers, whose identifiers its
 * macros would otherwise rename), then board_mega2560.h, the only place the firmware names pins. */
#define _AVR_IO_H_ 1
#define _SFR_IO8(a) ((a) + 0x20)
#define _SFR_IO16(a) ((a) + 0x20)
#define _SFR_MEM8(a) (a)
#define _SFR_MEM16(a) (a)
#define _SFR_MEM32(a) (a)
#include <avr/iom2560.h>
#include "avr/board_mega2560.h"

#define PORT_OF(ddr) ((ddr) + 1)                          /* PORTx follows DDRx in the AVR's register map */
#define PORT_LETTER(pin) ((char)('A' + ((pin) - PINA) / 3))  /* PINx, DDRx, PORTx per port, A..G in order */
#define BOOT_BASE 0x3E000u   /* BOOTSZ = 00: 4096-word boot section, where BOOTRST points */
#define DEFAULT_CYCLES_PER_BYTE 640u  /* 10 bits at 250000 Bd */

static avr_t *avr;
static avr_uart_t *uart0;
static avr_irq_t *uart_in_irq;
static avr_irq_t *adc_irqs;
static uint64_t cycle_base;       /* cycles lost to simavr resets, so reported cycles stay monotonic */
static avr_cycle_count_t last_raw;
static int stopped;
static uint8_t estop_level = 1;

/* Output event buffer and the pending run of UART bytes. */
static uint8_t *out;
static size_t out_len, out_cap;
static uint8_t tx_run[255];
static int tx_len;

/* Host -> MCU byte queue, drained at the line rate. */
static uint8_t rxq[65536];
static uint16_t rx_head, rx_tail;
static int rx_armed;

/* Last sampled outputs. */
static int last_a = -1, last_c = -1, last_led = -1, last_pump = -1;

/* Statistics. */
static uint64_t ticks, tick_sum;
static uint32_t tick_max, tick_last, rx_overruns, rx_bytes, tx_bytes, resets;
static int in_tick;
static uint64_t tick_start;

// Total MCU cycles since the harness started.
static uint64_t now(void) { return cycle_base + avr->cycle; }

// Appends n bytes to the output buffer.
static void put(const void *p, size_t n) {
	if (out_len + n > out_cap) {
		out_cap = (out_len + n) * 2;
		out = realloc(out, out_cap);
		if (!out) { perror("softgrip-avr-harness"); exit(3); }
	}
	memcpy(out + out_len, p, n);
	out_len += n;
}
// Appends one byte.
static void put8(uint8_t v) { put(&v, 1); }
// Appends a little-endian integer of n bytes.
static void put_le(uint64_t v, int n) { for (int i = 0; i < n; i++) put8((uint8_t)(v >> (8 * i))); }

// Moves the pending UART bytes into the output as one 'T' event.
static void flush_tx(void) {
	if (!tx_len) return;
	put8('T'); put8((uint8_t)tx_len); put(tx_run, tx_len);
	tx_len = 0;
}
// Writes the output buffer to stdout.
static FILE *proto;   /* the protocol stream: the original stdout; simavr's own messages go to stderr */
static void flush_out(void) {
	flush_tx();
	if (out_len && fwrite(out, 1, out_len, proto) != out_len) exit(0);
	fflush(proto);
	out_len = 0;
}

// UART0 transmitted a byte.
static void on_uart_out(struct avr_irq_t *irq, uint32_t value, void *param) {
	(void)irq; (void)param;
	tx_run[tx_len++] = (uint8_t)value;
	tx_bytes++;
	if (tx_len == sizeof tx_run) flush_tx();
}

// Unread bytes in simavr's receive FIFO.
static int rx_fifo_count(void) { return (uart0->input.write - uart0->input.read) & (uart_fifo_fifo_size - 1); }

// Delivers one host byte per byte-time; drops it like a real overrun when the firmware left 2 unread.
static avr_cycle_count_t rx_pump(avr_t *a, avr_cycle_count_t when, void *param) {
	(void)a; (void)param;
	if (rx_head == rx_tail) { rx_armed = 0; return 0; }
	uint8_t b = rxq[rx_tail++];
	rx_bytes++;
	/* simavr holds the byte being presented in its FIFO too, so 3 queued = USART FIFO (2) + shift register full */
	if (rx_fifo_count() >= 3) rx_overruns++;
	else avr_raise_irq(uart_in_irq, b);
	avr_cycle_count_t cpb = uart0->cycles_per_byte ? uart0->cycles_per_byte : DEFAULT_CYCLES_PER_BYTE;
	return when + cpb;
}

// Starts the receive pump if it is idle.
static void arm_rx(void) {
	if (rx_armed || rx_head == rx_tail) return;
	avr_cycle_count_t cpb = uart0->cycles_per_byte ? uart0->cycles_per_byte : DEFAULT_CYCLES_PER_BYTE;
	avr_cycle_timer_register(avr, cpb, rx_pump, NULL);
	rx_armed = 1;
}

// Pump duty (0..65535) from Timer2's compare-output mode, waveform mode and OCR2A, or the plain pin level.
static int pump_duty(const uint8_t *d) {
	if (!(d[SG_PUMP_DDR] & (1 << SG_PUMP_BIT))) return 0;
	int com = (d[TCCR2A] >> COM2A0) & 3;
	int wgm = (d[TCCR2A] & 3) | ((d[TCCR2B] >> (WGM22 - 2)) & 4);
	int running = (d[TCCR2B] & 7) != 0;
	if (running && (com == 2 || com == 3) && (wgm == 1 || wgm == 3)) {
		uint32_t ocr = d[OCR2A];
		uint32_t on = (wgm == 3) ? ((ocr + 1) * 65535u) / 256u : (ocr * 65535u) / 255u;
		return com == 2 ? (int)on : (int)(65535u - on);
	}
	return (d[PORT_OF(SG_PUMP_DDR)] & (1 << SG_PUMP_BIT)) ? 65535 : 0;
}

// Emits an output edge: 'P' (port letter, level) or 'M' (pump duty); a running batch's plant takes it too.
static void emit_edge(char op, char kind, uint32_t value) {
	uint64_t t = now();
	flush_tx(); put8((uint8_t)op); put_le(t, 8);
	if (op == 'P') { put8((uint8_t)kind); put8((uint8_t)value); }
	else put_le(value, 2);
	if (pl_running) pl_edge(t, kind, value);
}

// Samples valves, exhaust, LED, pump and the tick marker after an instruction; emits changes.
static void sample_outputs(void) {
	const uint8_t *d = avr->data;
	int a = d[SG_VALVE_PORT] & d[SG_VALVE_DDR];
	int c = d[SG_EXHAUST_PORT] & d[SG_EXHAUST_DDR];
	int led = (d[SG_LED_PORT] & d[SG_LED_DDR]) >> SG_LED_BIT & 1;
	int mark = d[SG_TICK_MARK] != 0;
	if (mark != in_tick) {
		uint64_t t = now();
		if (mark) tick_start = t;
		else {
			uint32_t n = (uint32_t)(t - tick_start);
			ticks++; tick_sum += n; tick_last = n;
			if (n > tick_max) tick_max = n;
		}
		in_tick = mark;
	}
	if (a != last_a) { emit_edge('P', 'A', (uint32_t)a); last_a = a; }
	if (c != last_c) { emit_edge('P', 'C', (uint32_t)c); last_c = c; }
	if (led != last_led) { emit_edge('P', 'B', (uint32_t)led << 7); last_led = led; }
	if (d[TCCR2A] | d[PORT_OF(SG_PUMP_DDR)] | last_pump) {  /* cheap pre-check: nothing to do while all of it is zero */
		int p = pump_duty(d);
		if (p != last_pump) { emit_edge('M', 'M', (uint32_t)p); last_pump = p; }
	}
}

// Cycles per UART0 character from UBRR0, U2X0 and the frame format (start + data + parity + stop bits).
static uint32_t uart_frame_cycles(const uint8_t *d) {
	uint32_t ubrr = ((uint32_t)(d[UBRR0H] & 0x0F) << 8) | d[UBRR0L];
	uint32_t per_bit = ((d[UCSR0A] & (1 << U2X0)) ? 8u : 16u) * (ubrr + 1);
	uint32_t data = 5 + ((d[UCSR0C] >> UCSZ00) & 3) + ((d[UCSR0B] & (1 << UCSZ02)) ? 4 : 0);
	if (data > 9) data = 9;
	uint32_t parity = (d[UCSR0C] & (1 << UPM01)) ? 1 : 0;
	uint32_t stop = (d[UCSR0C] & (1 << USBS0)) ? 2 : 1;
	return per_bit * (1 + data + parity + stop);
}

// simavr 1.6 times a character as 11 bits at the rate set before U2X: keep it at the configured 8N1 rate.
static void fix_uart_timing(void) {
	static uint8_t sig[5] = { 0xFF, 0xFF, 0xFF, 0xFF, 0xFF };
	static uint32_t want;
	const uint8_t *d = avr->data;
	uint8_t now_sig[5] = { d[UBRR0L], d[UBRR0H], d[UCSR0A] & (1 << U2X0), d[UCSR0B] & (1 << UCSZ02), d[UCSR0C] };
	if (memcmp(sig, now_sig, sizeof sig)) { memcpy(sig, now_sig, sizeof sig); want = uart_frame_cycles(d); }
	if (uart0->cycles_per_byte != want) uart0->cycles_per_byte = want;
}

// Called by simavr after the firmware wrote one of the watched registers.
static void on_io_write(struct avr_irq_t *irq, uint32_t value, void *param) {
	(void)irq; (void)value;
	uintptr_t addr = (uintptr_t)param;
	if (addr >= UCSR0A && addr <= UBRR0H) fix_uart_timing();
	else sample_outputs();
}

// Hooks the registers whose writes change an output, the tick marker or the UART timing.
static void watch_registers(void) {
	static const uint16_t regs[] = { SG_VALVE_DDR, SG_VALVE_PORT, SG_EXHAUST_DDR, SG_EXHAUST_PORT, SG_PUMP_DDR,
		PORT_OF(SG_PUMP_DDR), SG_LED_DDR, SG_LED_PORT, SG_TICK_MARK, TCCR2A, TCCR2B, OCR2A, UCSR0A, UCSR0B, UCSR0C,
		UBRR0L, UBRR0H };
	for (unsigned i = 0; i < sizeof regs / sizeof regs[0]; i++)
		avr_irq_register_notify(avr_iomem_getirq(avr, regs[i], NULL, AVR_IOMEM_IRQ_ALL), on_io_write,
			(void *)(uintptr_t)regs[i]);
}

// Keeps the cycle count monotonic across resets simavr performs itself (watchdog).
static void track_cycles(void) {
	if (avr->cycle < last_raw) { cycle_base += last_raw - avr->cycle; resets++; }
	last_raw = avr->cycle;
}

// Applies the external wiring: the e-stop input (SG_ESTOP_*), pulled up or pressed.
static void apply_inputs(void) {
	avr_irq_t *pin = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(PORT_LETTER(SG_ESTOP_PIN)), SG_ESTOP_BIT);
	/* a reset clears PINE but not the IRQ's cached value, and an unchanged value is filtered: re-assert it */
	avr_raise_irq(pin, !estop_level);
	avr_raise_irq(pin, estop_level);
}

// Clears simavr's default UART flags (stdio printing, poll-sleep) so binary traffic flows.
static void clear_uart_flags(void) {
	uint32_t f = 0;
	avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &f);
	f &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
	avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &f);
}

// The run loop never sleeps in real time: Python paces the emulation.
static void no_sleep(avr_t *a, avr_cycle_count_t how_long) { (void)a; (void)how_long; }

// Wakes a sleeping core at the end of an advance so it cannot overshoot.
static avr_cycle_count_t advance_end(avr_t *a, avr_cycle_count_t when, void *param) {
	(void)a; (void)when; (void)param;
	return 0;
}

// Runs the MCU for n cycles (time passes without execution once it has stopped).
static void run_cycles(uint32_t n) {
	uint64_t target = now() + n;
	if (!stopped) avr_cycle_timer_register(avr, n, advance_end, NULL);
	while (now() < target) {
		if (stopped) { cycle_base += target - now(); break; }
		int st = avr_run(avr);
		track_cycles();
		if (st == cpu_Done || st == cpu_Crashed) {
			stopped = 1;
			flush_tx(); put8('C'); put8((uint8_t)st);
		}
	}
}

// The 'A' command: n cycles, then 'D'.
static void advance(uint32_t n) {
	run_cycles(n);
	flush_tx(); put8('D'); put_le(now(), 8);
}

// Resets the MCU as the RESET pin does: registers and RAM state restart, flash and EEPROM stay.
static void reset_mcu(uint8_t mcusr) {
	uint64_t before = now();
	avr_reset(avr);
	cycle_base = before - avr->cycle;
	last_raw = avr->cycle;
	avr->data[MCUSR] = mcusr;
	stopped = 0;
	in_tick = 0;
	rx_head = rx_tail = 0;   /* bytes in flight are lost across a reset */
	rx_armed = 0;            /* avr_reset dropped every cycle timer */
	clear_uart_flags();
	apply_inputs();
	resets++;
	fix_uart_timing();
	sample_outputs();
	flush_tx(); put8('D'); put_le(now(), 8);
}

/* Command bytes read from stdin but not parsed yet: one read() brings a whole step's commands. */
static uint8_t inbuf[1 << 16];
static size_t in_pos, in_len;

// Reads exactly n bytes from stdin through inbuf; exits when Python has gone.
static void read_exact(void *p, size_t n) {
	uint8_t *b = p;
	while (n) {
		if (in_pos == in_len) {
			ssize_t r = read(0, inbuf, sizeof inbuf);
			if (r <= 0) { avr_terminate(avr); exit(0); }
			in_pos = 0; in_len = (size_t)r;
		}
		size_t k = in_len - in_pos < n ? in_len - in_pos : n;
		memcpy(b, inbuf + in_pos, k);
		in_pos += k; b += k; n -= k;
	}
}
// Reads a little-endian integer of n bytes from stdin.
static uint64_t read_le(int n) {
	uint8_t b[8];
	uint64_t v = 0;
	read_exact(b, (size_t)n);
	for (int i = n - 1; i >= 0; i--) v = (v << 8) | b[i];
	return v;
}

static uint32_t analog_units[8];

// Feeds one input so simavr's floor(v * 1023 / vref) equals the ideal AVR transfer round(v * 1024 / vref)
// (first code transition at 0.5 LSB, as the datasheet defines the ideal ADC).
static void feed_analog(int index) {
	uint64_t vref = avr->avcc ? avr->avcc : 1;
	uint64_t x = ((uint64_t)analog_units[index] * 1024u * 2u + vref + 2045u) / 2046u;
	avr_raise_irq(adc_irqs + index, (uint32_t)x);
}

// Sets an analog input or the reference (the inputs are re-fed against a new reference).
static void set_analog(uint8_t index, uint32_t units) {
	if (index == LS_VREF_INDEX) {
		if (units == avr->avcc) return;
		avr->vcc = avr->avcc = avr->aref = units;
		for (int i = 0; i < 8; i++) feed_analog(i);
		return;
	}
	if (index >= 8) return;   /* simavr 1.6 keeps only ADC0..ADC7 on the 2560 */
	analog_units[index] = units;
	feed_analog(index);
}

// The 'L' command: a batch of steps with the plant inside the harness (plant_loop.h), then 'Y' and 'D'.
static void run_batch(void) {
	uint32_t step_cycles;
	uint32_t steps = pl_begin(read_exact, now(), &step_cycles);
	for (uint32_t i = 0; i < steps; i++) {
		run_cycles(step_cycles);
		pl_end_step(now(), i, set_analog);
	}
	flush_tx(); pl_finish(put); put8('D'); put_le(now(), 8);
}

// Loads the Mega's stk500v2 bootloader (and optionally an application) and boots into the bootloader.
static void load_bootloader(const char *boot_hex, const char *app_hex) {
	const char *files[2] = { app_hex, boot_hex };
	for (int f = 0; f < 2; f++) {
		if (!files[f]) continue;
		ihex_chunk_p chunks = NULL;
		int n = read_ihex_chunks(files[f], &chunks);
		if (n <= 0) { fprintf(stderr, "softgrip-avr-harness: cannot read %s\n", files[f]); exit(2); }
		for (int i = 0; i < n; i++)
			avr_loadcode(avr, chunks[i].data, chunks[i].size, chunks[i].baseaddr);
		free_ihex_chunks(chunks);
	}
	avr->fuse[AVR_FUSE_HIGH] = 0xD8;   /* BOOTSZ=00, BOOTRST programmed: as the Mega ships */
	avr->reset_pc = BOOT_BASE;         /* simavr ignores BOOTRST: point the reset vector at the boot section */
	avr->codeend = avr->flashend;
	avr->pc = BOOT_BASE;
}

// Finds the UART0 module inside the simavr core.
static avr_uart_t *find_uart0(void) {
	for (avr_io_t *p = avr->io_port; p; p = p->next)
		if (p->kind && !strcmp(p->kind, "uart") && ((avr_uart_t *)p)->name == '0') return (avr_uart_t *)p;
	fprintf(stderr, "softgrip-avr-harness: no UART0 in this core\n");
	exit(2);
}

// Answers the statistics command.
static void send_stats(void) {
	flush_tx(); put8('S'); put_le(now(), 8); put_le(ticks, 8); put_le(tick_sum, 8);
	put_le(tick_max, 4); put_le(tick_last, 4); put_le(rx_overruns, 4); put_le(rx_bytes, 4);
	put_le(tx_bytes, 4); put_le(resets, 4); put_le((uint32_t)uart0->cycles_per_byte, 4);
}

int main(int argc, char **argv) {
	const char *elf = NULL, *boot = NULL, *app = NULL;
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--bootloader") && i + 1 < argc) boot = argv[++i];
		else if (!strcmp(argv[i], "--hex") && i + 1 < argc) app = argv[++i];
		else elf = argv[i];
	}
	if (!elf && !boot) {
		fprintf(stderr, "usage: softgrip-avr-harness FIRMWARE.elf | --bootloader BOOT.hex [--hex APP.hex]\n");
		return 2;
	}
	proto = fdopen(dup(1), "wb");
	dup2(2, 1);
	avr = avr_make_mcu_by_name("atmega2560");
	if (!avr) { fprintf(stderr, "softgrip-avr-harness: simavr has no atmega2560\n"); return 2; }
	avr_init(avr);
	avr->log = LOG_ERROR;
	if (elf) {
		elf_firmware_t fw;
		memset(&fw, 0, sizeof fw);
		if (elf_read_firmware(elf, &fw) != 0) { fprintf(stderr, "softgrip-avr-harness: cannot read %s\n", elf); return 2; }
		strcpy(fw.mmcu, "atmega2560");
		fw.frequency = LS_F_CPU;
		avr_load_firmware(avr, &fw);
	} else {
		load_bootloader(boot, app);
	}
	avr->frequency = LS_F_CPU;
	avr->vcc = avr->avcc = avr->aref = 5000000 / LS_ADC_UNIT_UV;
	avr->sleep = no_sleep;
	uart0 = find_uart0();
	uart_in_irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_uart_out, NULL);
	adc_irqs = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, 0);
	avr->data[MCUSR] = 1 << PORF;   /* power-on reset */
	clear_uart_flags();
	apply_inputs();
	watch_registers();
	static char obuf[1 << 16];
	setvbuf(proto, obuf, _IOFBF, sizeof obuf);

	for (;;) {
		uint8_t op;
		read_exact(&op, 1);
		switch (op) {
		case 'A': advance((uint32_t)read_le(4)); break;
		case 'V': { uint8_t idx = (uint8_t)read_le(1); set_analog(idx, (uint32_t)read_le(4)); continue; }
		case 'U': {
			uint16_t n = (uint16_t)read_le(2);
			uint8_t buf[65535];
			read_exact(buf, n);
			for (uint16_t i = 0; i < n; i++) {
				if ((uint16_t)(rx_head + 1) == rx_tail) { rx_overruns++; continue; }
				rxq[rx_head++] = buf[i];
			}
			arm_rx();
			continue;
		}
		case 'E': estop_level = (uint8_t)read_le(1) ? 1 : 0; apply_inputs(); continue;
		case 'X': reset_mcu((uint8_t)read_le(1)); break;
		case 'K': pl_load(read_exact); continue;
		case 'L': run_batch(); break;
		case 'S': send_stats(); break;
		case 'W': {
			uint16_t addr = (uint16_t)read_le(2), n = (uint16_t)read_le(2);
			uint8_t buf[LS_EEPROM_SIZE];
			if (n > sizeof buf) n = sizeof buf;
			read_exact(buf, n);
			avr_eeprom_desc_t d = { .ee = buf, .offset = addr, .size = n };
			avr_ioctl(avr, AVR_IOCTL_EEPROM_SET, &d);
			continue;
		}
		case 'R': {
			uint16_t addr = (uint16_t)read_le(2), n = (uint16_t)read_le(2);
			uint8_t buf[LS_EEPROM_SIZE];
			if (n > sizeof buf) n = sizeof buf;
			memset(buf, 0xFF, n);
			avr_eeprom_desc_t d = { .ee = buf, .offset = addr, .size = n };
			avr_ioctl(avr, AVR_IOCTL_EEPROM_GET, &d);
			flush_tx(); put8('R'); put_le(n, 2); put(buf, n);
			break;
		}
		case 'Q': flush_out(); avr_terminate(avr); return 0;
		default: fprintf(stderr, "softgrip-avr-harness: bad command 0x%02x\n", op); return 2;
		}
		flush_out();
	}
}
