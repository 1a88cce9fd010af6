/* Runner of kernel_check: loads the AVR program in simavr, runs it to its done flag (GPIOR2 = 0xA5) and prints the
 * mismatch count (GPIOR1). Exit status 0 only when every case matched. */
#include <stdio.h>
#include <string.h>

#include "sim_avr.h"
#include "sim_elf.h"

// Runs the program given on the command line to its done flag and prints the mismatch count.
int main(int argc, char **argv) {
	if (argc != 2) { fprintf(stderr, "usage: kernel_check_run PROGRAM.elf\n"); return 2; }
	elf_firmware_t fw;
	memset(&fw, 0, sizeof fw);
	if (elf_read_firmware(argv[1], &fw)) { fprintf(stderr, "cannot read %s\n", argv[1]); return 2; }
	avr_t *avr = avr_make_mcu_by_name("atmega2560");
	if (!avr) return 2;
	avr_init(avr);
	avr->log = LOG_ERROR;
	avr_load_firmware(avr, &fw);
	avr->frequency = 16000000;
	for (unsigned long long i = 0; i < 4000000000ULL; i++) {
		int st = avr_run(avr);
		if (st == cpu_Done || st == cpu_Crashed) { fprintf(stderr, "cpu stopped (%d)\n", st); return 2; }
		if (avr->data[0x4B] == 0xA5) break;  /* GPIOR2 */
	}
	unsigned bad = avr->data[0x4A];         /* GPIOR1 */
	printf("kernel_check: %u mismatching cases (of 100000 operand pairs x 3 multiplies) after %llu cycles\n", bad,
	       (unsigned long long)avr->cycle);
	return bad ? 1 : 0;
}
