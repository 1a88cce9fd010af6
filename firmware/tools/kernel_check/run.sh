#!/bin/sh
# Builds and runs kernel_check: the hand-written AVR kernels (PID update, sensor filter, coil state machine) against their C
# references, both built for the AVR and run in simavr. Not part of the test run; run it after touching
# firmware/src/avr/pid_update.cpp, sensor_filter.cpp, valve_advance.cpp or their references.
#   sh firmware/tools/kernel_check/run.sh        (from the repository root)
set -e
out=build/kernel_check
mkdir -p $out
avr-g++ -mmcu=atmega2560 -Os -std=gnu++11 -Wall -Wextra -Werror -Ifirmware/src -Ifirmware/src/core -DSG_CHANNELS=4 \
  -o $out/kernel_check.elf firmware/tools/kernel_check/kernel_check_avr.cpp firmware/src/avr/pid_update.cpp \
  firmware/src/avr/sensor_filter.cpp firmware/src/avr/valve_advance.cpp
cc -O2 -std=gnu11 -Wall -Wextra -o $out/kernel_check_run firmware/tools/kernel_check/kernel_check_run.c \
  $(pkg-config --cflags --libs simavr 2>/dev/null || echo -I/usr/include/simavr -lsimavr)
$out/kernel_check_run $out/kernel_check.elf
