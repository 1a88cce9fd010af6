#!/bin/sh
# Builds and runs kernel_check: the firmware's hand-written AVR code that can be checked in isolation (the
# 16x16 multiplies of avr/mul16.h) against the C it stands in for, built for the AVR and run in simavr.
# Run by tests/firmware/test_avr_kernels.py; run it by hand after touching firmware/src/avr/mul16.h.
#   sh firmware/tools/kernel_check/run.sh        (from the repository root)
set -e
out=build/kernel_check
mkdir -p $out
avr-g++ -mmcu=atmega2560 -Os -std=gnu++11 -Wall -Wextra -Werror -Ifirmware/src -Ifirmware/src/core -DSG_CHANNELS=4 \
  -o $out/kernel_check.elf firmware/tools/kernel_check/kernel_check_avr.cpp
cc -O2 -std=gnu11 -Wall -Wextra -o $out/kernel_check_run firmware/tools/kernel_check/kernel_check_run.c \
  $(pkg-config --cflags --libs simavr 2>/dev/null || echo -I/usr/include/simavr -lsimavr)
$out/kernel_check_run $out/kernel_check.elf
