"""HIL, DTR as the Mega's USB bridge drives it: the README's separate commands share one boot of the board.

The host clears HUPCL (softgrip.transport), so only the first open raises DTR and resets; a close with HUPCL set
and a B0 hang-up drop DTR, and the next rise resets (what `softgrip flash` uses to enter the bootloader)."""
from __future__ import annotations

import json
import subprocess
import sys
import termios

import pytest
import serial

from tooling import ROOT
from hil import require_backend

from softgrip.client import Device
from softgrip.emulator import Emulator
from softgrip.flashing import pulse_dtr
from softgrip.logs import read_log


# Runs `softgrip --port PORT ARGS...` as its own process; returns stdout.
def cli(port: str, *args: str) -> str:
    proc = subprocess.run([sys.executable, "-m", "softgrip", "--port", port, *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


# Uptime (s) and reset causes the board reports to `softgrip info --json`.
def info(port: str) -> tuple[float, list[str]]:
    got = json.loads(cli(port, "info", "--json"))
    return got["status"]["uptime"], got["identity"]["reset_cause"]


@pytest.mark.parametrize("backend", ["avr", "native"])
def test_separate_commands_keep_the_setpoint_and_the_board_keeps_running(backend, tmp_path):
    require_backend(backend)
    with Emulator(backend=backend, speed="realtime") as emu:
        assert "setpoint 50.0 kPa" in cli(emu.port, "set", "1", "50kPa")
        up1, cause = info(emu.port)
        table = cli(emu.port, "stream", "--seconds", "0.5", "--rate", "20")
        rows = [ln.split("|") for ln in table.splitlines() if ln.strip()[:1].isdigit()]
        assert rows, table
        assert all(float(r[1].split()[1]) == pytest.approx(50.0) for r in rows)     # ch1 set column
        assert all("PID" in r[1] for r in rows)
        log = tmp_path / "held.csv"
        cli(emu.port, "record", str(log), "--seconds", "0.5", "--rate", "100")
        rec = read_log(log)
        assert rec.setpoint[:, 0] == pytest.approx(50e3, abs=100)
        up2, _ = info(emu.port)
        assert up2 > up1 > 0.0                    # one boot: the uptime keeps growing across five processes
        assert cause == 2                         # EXTERNAL: the first open's DTR rise
        s = emu.stats()
        assert s.port_opens == 5
        assert s.dtr_resets == 1


def test_hupcl_close_and_b0_hangup_drop_dtr_and_the_next_rise_resets():
    require_backend("avr")
    with Emulator(backend="avr", speed="max") as emu:
        with Device.open(emu.port, timeout=30):
            pass                                  # the host clears HUPCL: DTR stays up after this close
        with Device.open(emu.port, timeout=30) as dev:
            assert dev.status().uptime > 1.0      # not restarted
        assert emu.stats().dtr_resets == 1
        with serial.Serial(emu.port, 250000) as raw:       # a program that leaves HUPCL set, as the default is
            attrs = termios.tcgetattr(raw.fileno())
            attrs[2] |= termios.HUPCL
            termios.tcsetattr(raw.fileno(), termios.TCSANOW, attrs)
            emu.wait_emulated(0.2)
        emu.wait_emulated(0.2)
        closed = emu.emulated_time
        with Device.open(emu.port, timeout=30) as dev:
            assert dev.status().uptime < emu.emulated_time - closed   # restarted by the DTR rise of this open
            assert "EXTERNAL" in dev.identity.reset_causes()
        assert emu.stats().dtr_resets == 2
        emu.wait_emulated(0.3)
        before = emu.emulated_time
        pulse_dtr(emu.port)                                # B0, then the speed back: a DTR pulse
        emu.wait_emulated(0.05)
        assert emu.stats().dtr_resets == 3
        with Device.open(emu.port, timeout=30) as dev:      # DTR stayed up: this open does not reset
            assert dev.status().uptime < emu.emulated_time - before
        assert emu.stats().dtr_resets == 3
