"""The AVR build: `make firmware` with Debian's avr-gcc produces the ELF and HEX within the budgets."""
from __future__ import annotations

import re
import subprocess

from tooling import require_tool
from softgrip.bench.firmware import ELF, ROOT, avr_sizes, build_firmware


def test_make_firmware_meets_budgets():
    require_tool("avr-gcc", "gcc-avr")
    elf = build_firmware()
    assert elf.exists() and elf.with_suffix(".hex").exists()
    sizes = avr_sizes(elf)
    assert sizes["flash"] <= 32 * 1024, sizes
    assert sizes["ram"] <= 2 * 1024, sizes


def test_only_the_avr_layer_touches_registers():
    core = ROOT / "firmware" / "src" / "core"
    for src in list(core.glob("*.cpp")) + list(core.glob("*.h")):
        text = re.sub(r"//[^\n]*|/\*.*?\*/", "", src.read_text(), flags=re.S)  # code only, not comments
        assert "<avr/" not in text and "util/" not in text, src
        for reg in ("PORTA", "DDRA", "TCCR1", "ADMUX", "UDR0", "MCUSR", "GPIOR0"):
            assert reg not in text, (src, reg)


def test_firmware_vectors_and_baud(tmp_path):
    require_tool("avr-gcc", "gcc-avr")
    elf = build_firmware()
    syms = subprocess.run(["avr-nm", "-C", str(elf)], capture_output=True, text=True, check=True).stdout
    for isr in ("__vector_17", "__vector_25", "__vector_26", "__vector_29"):  # T1 COMPA, USART0 RX/UDRE, ADC
        assert isr in syms, isr
    assert "sg_read_mcusr" in syms
    # Other channel counts and bauds build too (flash budget; RAM only at the default 4 channels).
    for extra in (["SG_CHANNELS=1"], ["SG_CHANNELS=8", "SG_BAUD=1000000"]):
        out = tmp_path / extra[0]
        built = build_firmware(extra + [f"BUILD={out}"])
        elf_alt = out / "firmware" / built.name
        assert avr_sizes(elf_alt)["flash"] <= 32 * 1024
