# Firmware build (included by the top-level Makefile). Debian gcc-avr 5.4 + avr-libc.
#   make firmware        -> build/firmware/softgrip-mega2560.elf and .hex, prints avr-size
#   make firmware-flash  -> avrdude to $(PORT) (default /dev/ttyACM0) through the Mega's stk500v2 bootloader
#   make firmware-test   -> the native core tests (pytest tests/firmware)
# Options: SG_CHANNELS=1..8 (default 4), SG_BAUD=115200|250000|500000|1000000 (default 250000),
#   SG_CONTROL_TICKS=1|2|4|8 (ticks between a channel's control updates, default 4: 250 Hz).

FW_DIR      := firmware/src
FW_BUILD    := $(BUILD)/firmware
FW_ELF      := $(FW_BUILD)/softgrip-mega2560.elf
FW_HEX      := $(FW_BUILD)/softgrip-mega2560.hex
AVR_CXX     ?= avr-g++
AVR_OBJCOPY ?= avr-objcopy
AVR_SIZE    ?= avr-size
AVRDUDE     ?= avrdude
PORT        ?= /dev/ttyACM0
SG_CHANNELS ?= 4
SG_BAUD     ?= 250000
SG_CONTROL_TICKS ?= 4
FW_OPT      ?= -Os
FW_GIT_HASH := $(shell git rev-parse --short=8 HEAD 2>/dev/null || echo 0)

FW_SOURCES  := $(wildcard $(FW_DIR)/core/*.cpp) $(wildcard $(FW_DIR)/avr/*.cpp) $(FW_DIR)/main.cpp
FW_OBJECTS  := $(patsubst $(FW_DIR)/%.cpp,$(FW_BUILD)/obj/%.o,$(FW_SOURCES))

FW_CXXFLAGS := -mmcu=atmega2560 -DF_CPU=16000000UL $(FW_OPT) -g -flto -std=gnu++11 \
  -ffunction-sections -fdata-sections -fno-exceptions -fno-threadsafe-statics \
  -Wall -Wextra -Werror -I$(FW_DIR) \
  -DSG_FLASH='__attribute__((__progmem__))' \
  -DSG_CHANNELS=$(SG_CHANNELS) -DSG_BAUD=$(SG_BAUD)UL -DSG_CONTROL_TICKS=$(SG_CONTROL_TICKS) -DSG_GIT_HASH=0x$(FW_GIT_HASH)UL
FW_LDFLAGS  := -mmcu=atmega2560 $(FW_OPT) -g -flto -Wl,--gc-sections

.PHONY: firmware firmware-flash firmware-test
firmware: $(FW_HEX)
	@$(AVR_SIZE) -A $(FW_ELF) | awk '/^\.text|^\.data|^\.bss|^\.noinit/'
	@$(AVR_SIZE) $(FW_ELF)

$(FW_ELF): $(FW_OBJECTS)
	$(AVR_CXX) $(FW_LDFLAGS) -o $@ $^

$(FW_HEX): $(FW_ELF)
	$(AVR_OBJCOPY) -O ihex -R .eeprom $< $@

# The git hash is part of the flags, so a new commit rebuilds commands.o (the IDENTIFY reply).
$(FW_BUILD)/flags.txt: FORCE
	$(shell mkdir -p $(FW_BUILD))$(file >$@.new,$(FW_CXXFLAGS))
	@cmp -s $@.new $@ || mv $@.new $@; rm -f $@.new

$(FW_BUILD)/obj/%.o: $(FW_DIR)/%.cpp $(FW_BUILD)/flags.txt
	@mkdir -p $(@D)
	$(AVR_CXX) $(FW_CXXFLAGS) -MMD -MP -c -o $@ $<

-include $(FW_OBJECTS:.o=.d)

firmware-flash: $(FW_HEX)
	$(AVRDUDE) -p atmega2560 -c wiring -P $(PORT) -b 115200 -D -U flash:w:$(FW_HEX):i

firmware-test:
	$(PY) -m pytest -q tests/firmware

.PHONY: FORCE
FORCE:
