#!/bin/sh
# Builds and runs kernel_check: the hand-written AVR kernels (PID update, sensor filter, rate-limited PID,
# trajectory PID, every channel's coils) against their C references, both built for the AVR and run in simavr.
# Run by tests/firmware/test_avr_kernels.py; run it by hand after touching firmware/src/avr/pid_update.cpp, sensor_filter.cpp,
# pid_ramp.cpp, trajectory_pid.cpp, coil_drive.cpp or their references.
#   sh firmware/tools/kernel_check/run.sh        (from the repository root)
set -e
out=build/kernel_check
mkdir -p $out
avr-g++ -mmcu=atmega2560 -Os -std=gnu++11 -Wall -Wextra -Werror -Ifirmware/src -Ifirmware/src/core -DSG_CHANNELS=4 \
  -o $out/kernel_check.elf firmware/tools/kernel_check/kernel_check_avr.cpp firmware/src/avr/pid_update.cpp \
  firmware/src/avr/sensor_filter.cpp firmware/src/avr/pid_ramp.cpp firmware/src/avr/trajectory_pid.cpp \
  firmware/src/avr/coil_drive.cpp
cc -O2 -std=gnu11 -Wall -Wextra -o $out/kernel_check_run firmware/tools/kernel_check/kernel_check_run.c \
  $(pkg-config --cflags --libs simavr 2>/dev/null || echo -I/usr/include/simavr -lsimavr)
$out/kernel_check_run $out/kernel_check.elf
