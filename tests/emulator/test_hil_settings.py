"""HIL, settings: saved settings survive a reset; a corrupted EEPROM image loads the defaults and says so."""
from __future__ import annotations

import pytest

from hil import board, has_fault

from softgrip import protocol as P
from softgrip.client import Device

EEPROM = 4096


@pytest.mark.parametrize("backend", ["avr", "native"])
def test_settings_survive_reset_and_corruption_loads_defaults(backend):
    default_kp = P.SETTINGS["kp"].default
    with board(backend, clear=False) as (emu, dev):
        assert has_fault(dev.status().faults, P.Fault.SETTINGS_DEFAULTED)   # a blank EEPROM
        blank = emu.eeprom_read(0, EEPROM)
        dev.clear_faults()
        dev.set_setting("kp", 3.5e-5, 2)
        dev.set_setting("link_timeout", 1.25)
        # a first save writes ~250 bytes at 3.4 ms each (about 0.9 s on a Mega): wait for its deferred ACK
        # instead of retrying (a retry while saving is answered BUSY; see docs/emulator.md, findings)
        dev.frames.ack_timeout, ack_timeout = 5.0, dev.frames.ack_timeout
        dev.save_settings()
        dev.frames.ack_timeout = ack_timeout
        saved = emu.eeprom_read(0, EEPROM)
        written = [i for i in range(EEPROM) if saved[i] != blank[i]]
        assert written, "SAVE_SETTINGS wrote nothing to the EEPROM"
        dev.close()

        emu.reset()                                   # the RESET pin: RAM state gone, EEPROM kept
        emu.wait_emulated(0.1)
        with Device.open(emu.port, timeout=30) as dev2:     # DTR stayed up: no second reset
            assert dev2.get_setting("kp", 2) == pytest.approx(3.5e-5, rel=1e-6)
            assert dev2.get_setting("link_timeout") == pytest.approx(1.25)
            assert not has_fault(dev2.status().faults, P.Fault.SETTINGS_DEFAULTED)

        middle = written[len(written) // 2]
        emu.eeprom_write(middle, bytes([saved[middle] ^ 0x10]))
        emu.reset()
        with Device.open(emu.port, timeout=30) as dev3:
            assert has_fault(dev3.status().faults, P.Fault.SETTINGS_DEFAULTED)
            assert dev3.get_setting("kp", 2) == pytest.approx(default_kp, rel=1e-6)
            assert dev3.get_setting("link_timeout") == pytest.approx(P.SETTINGS["link_timeout"].default)
        assert emu.stats().resets >= 3                  # the first open, two RESET pins (reopens keep DTR up)
