#!/bin/sh
# Builds and runs kernel_check: the firmware's hand-written AVR code checked in simavr against what it stands in
# for: the 16x16 multiplies of avr/mul16.h against the compiler's C products (kernel_check_avr.cpp), and the
# naked UART RX/UDRE handlers of avr/uart.cpp, linked in unchanged, against the byte stream they must deliver
# (uart_check_avr.cpp: every byte in order both ways, a burst into the full ring counted lost).
# Run by tests/firmware/test_avr_kernels.py; run it by hand after touching firmware/src/avr/mul16.h or uart.cpp.
#   sh firmware/tools/kernel_check/run.sh        (from the repository root)
set -e
out=build/kernel_check
dir=firmware/tools/kernel_check
mkdir -p $out
simavr_flags=$(pkg-config --cflags --libs simavr 2>/dev/null || echo -I/usr/include/simavr -lsimavr)
avr_flags="-mmcu=atmega2560 -Os -std=gnu++11 -Wall -Wextra -Werror -Ifirmware/src -DSG_CHANNELS=4 -DF_CPU=16000000UL -DSG_BAUD=250000UL"
avr-g++ $avr_flags -o $out/kernel_check.elf $dir/kernel_check_avr.cpp
avr-g++ $avr_flags -o $out/uart_check.elf $dir/uart_check_avr.cpp firmware/src/avr/uart.cpp
cc -O2 -std=gnu11 -Wall -Wextra -o $out/kernel_check_run $dir/kernel_check_run.c $simavr_flags
$out/kernel_check_run $out/kernel_check.elf
$out/kernel_check_run $out/uart_check.elf --uart
