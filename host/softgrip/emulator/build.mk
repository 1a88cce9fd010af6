# Emulator harnesses (included by the top-level Makefile).
#   make harness  -> build/emulator/softgrip-avr-harness     (simavr, libsimavr-dev)
#                    build/emulator/softgrip-native-harness  (firmware core + firmware/src/native/, host g++)
EMU_DIR := host/softgrip/emulator/harness
EMU_OUT := $(BUILD)/emulator
SIMAVR_FLAGS := $(shell pkg-config --cflags --libs simavr 2>/dev/null || echo -I/usr/include/simavr -lsimavr)
AVR_LIBC_INCLUDE ?= /usr/lib/avr/include   # avr-libc's register files (Debian avr-libc), searched after the host's
NATIVE_DIR := firmware/src/native
NATIVE_SRCS := $(wildcard firmware/src/core/*.cpp) $(wildcard $(NATIVE_DIR)/*.cpp)
NATIVE_HDRS := $(wildcard firmware/src/core/*.h) $(wildcard firmware/src/generated/*.h) $(wildcard $(NATIVE_DIR)/*.h) $(EMU_DIR)/lockstep.h
PLANT_LOOP := $(EMU_DIR)/plant_loop.c   # the plant inside both harnesses (batched lockstep), plain C that g++ also takes

.PHONY: harness harness-avr harness-native
harness: harness-avr harness-native
harness-avr: $(EMU_OUT)/softgrip-avr-harness
harness-native: $(EMU_OUT)/softgrip-native-harness

$(EMU_OUT)/softgrip-avr-harness: $(EMU_DIR)/avr_harness.c $(PLANT_LOOP) $(EMU_DIR)/plant_loop.h $(EMU_DIR)/lockstep.h firmware/src/avr/board_mega2560.h
	@mkdir -p $(EMU_OUT)
	$(CC) -O2 -std=gnu11 -Wall -Wextra -o $@ $< $(PLANT_LOOP) -I$(EMU_DIR) -Ifirmware/src -idirafter $(AVR_LIBC_INCLUDE) $(SIMAVR_FLAGS) -ldl -lm

$(EMU_OUT)/softgrip-native-harness: $(NATIVE_SRCS) $(NATIVE_HDRS) $(PLANT_LOOP) $(EMU_DIR)/plant_loop.h
	@mkdir -p $(EMU_OUT)
	$(CXX) -O2 -std=c++11 -Wall -Wextra -o $@ $(NATIVE_SRCS) -x c++ $(PLANT_LOOP) -x none -Ifirmware/src -Ifirmware/src/core \
	  -Ifirmware/src/generated -I$(EMU_DIR) $(if $(FW_GIT_HASH),-DSG_GIT_HASH=0x$(FW_GIT_HASH)UL) -ldl
