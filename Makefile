# softgrip build entry points. Sub-makefiles own their parts:
#   firmware/build.mk            firmware ELF/HEX (Debian avr-gcc) and native core tests
#   host/softgrip/emulator/build.mk  simavr and native emulator harnesses
PY ?= $(if $(wildcard .venv/bin/python),.venv/bin/python,python3)
BUILD := build

.PHONY: all firmware test bench demo protocol clean
all: firmware

-include firmware/build.mk
-include host/softgrip/emulator/build.mk

# Regenerates firmware/src/generated/protocol.h and host/softgrip/protocol/generated.py from the schema.
protocol:
	$(PY) tools/gen_protocol.py

# Runs the whole test suite (what ./scripts/test and CI run after set-up).
test:
	$(PY) -m pytest -q

# Prints every performance figure and writes build/bench.json.
bench:
	$(PY) -m softgrip.bench

clean:
	rm -rf $(BUILD)
