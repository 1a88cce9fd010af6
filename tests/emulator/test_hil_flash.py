"""HIL, flashing: `softgrip flash` (avrdude -c wiring) through the Mega's real stk500v2 bootloader on the pty."""
from __future__ import annotations

import subprocess
import sys

import pytest

from tooling import ROOT, require_tool
from hil import require_backend, require_bootloader

from softgrip import protocol as P
from softgrip.client import Device
from softgrip.emulator import Emulator
from softgrip.emulator.backends import HEX
from softgrip.errors import SoftgripError


def test_flash_through_the_bootloader_then_the_firmware_answers():
    require_backend("avr")
    require_tool("avrdude", "avrdude")
    require_bootloader()
    with Emulator(backend="avr", speed="max", bootloader=True, preload=False) as emu:
        with pytest.raises(SoftgripError):               # an erased flash: only the bootloader is there
            Device.open(emu.port, timeout=3).close()
        proc = subprocess.run([sys.executable, "-m", "softgrip", "--port", emu.port, "flash", "--hex", str(HEX)],
                              cwd=ROOT, capture_output=True, text=True, timeout=240)
        assert proc.returncode == 0, proc.stderr[-2000:]
        assert "flashed" in proc.stdout
        with Device.open(emu.port, timeout=30) as dev:
            assert dev.identity.schema_hash == P.SCHEMA_HASH
            assert dev.identity.channels == 4
        assert emu.stats().port_opens >= 3             # our probe, avrdude, the CLI's check, this open
