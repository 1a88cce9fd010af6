/* The lockstep protocol spoken by both emulator harnesses (simavr: avr_harness.c, native: firmware/src/native/)
 * over their stdin (commands from Python) and stdout (replies and events to Python). All integers little-endian.
 * Documented for people in docs/emulator.md; the Python side is host/softgrip/emulator/lockstep.py.
 *
 * Commands (Python -> harness), one opcode byte then the arguments:
 *   'A' u32 cycles            advance the MCU by this many 16 MHz cycles; answered by events, then 'D'
 *   'V' u8 index u32 value    analog input `index` (0..15) or the ADC reference (index 0xFE), in units of 100 uV
 *   'U' u16 n, n bytes        bytes from the host; the harness delivers them at the UART's line rate
 *   'E' u8 level              e-stop input PE4 level (1 = released, pulled up; 0 = pressed)
 *   'X' u8 mcusr              reset the MCU with these reset-cause bits in MCUSR; answered by 'D'
 *   'S'                       statistics; answered by 'S'
 *   'W' u16 addr u16 n bytes  write EEPROM bytes (the EEPROM survives resets inside one harness process)
 *   'R' u16 addr u16 n        read EEPROM bytes; answered by 'R' u16 n, n bytes
 *   'K' u16 n, n bytes        load the plant kernel: the path of the shared library softgrip.plant.ckernel built
 *   'L' batch                 run steps with the plant inside the harness (plant_loop.h); answered by events, 'Y', 'D':
 *       u32 steps, u32 cycles per step, u8 n channels, u8 channels fed, u8 flags (1 = 2/2 pairs, 2 = supply
 *       sensor, 4 = every step's row in 'Y'), u8 valve bits, u8 exhaust coil bits, u8 0, u16 NGP, NP, TABLE_N, NS, NGS (the plant layout),
 *       then doubles in the host's byte order: pump duty 0..1, vcc, v_min, v_max (V), GP, P, T, S, GS,
 *       sensor offset/gain/noise (3n), noise rows (steps x (n + 1))
 *   'Q'                       quit
 * Events and replies (harness -> Python):
 *   'P' u64 cycle u8 port u8 value   output level of port 'A' (valves), 'C' (exhaust) or 'B' (bit 7 LED) changed
 *   'M' u64 cycle u16 duty           pump duty changed, 0..65535 = 0..100 %
 *   'T' u8 n, n bytes                bytes the MCU transmitted on UART0
 *   'C' u8 state                     the MCU stopped (simavr cpu_Done = 6 / cpu_Crashed = 7); time still advances
 *   'Y' doubles                      end of a batch: S, GS, then the last step's (flag 4: every step's) end cycle
 *                                    and sensor row (sg_sense, 3n + 2)
 *   'D' u64 cycle                    the advance (reset, batch) is complete; the MCU's total cycle count
 *   'S' u64 cycle u64 ticks u64 tick_sum u32 tick_max u32 tick_last u32 rx_overruns u32 rx_bytes u32 tx_bytes
 *       u32 resets u32 uart_cycles_per_byte                (tick figures from the GPIOR0 marker; 0 when the backend cannot count cycles)
 */
#ifndef SOFTGRIP_LOCKSTEP_H
#define SOFTGRIP_LOCKSTEP_H

#define LS_F_CPU 16000000UL
#define LS_ADC_UNIT_UV 100   /* one 'V' unit in microvolts */
#define LS_VREF_INDEX 0xFE
#define LS_EEPROM_SIZE 4096

#endif
