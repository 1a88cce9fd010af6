"""The firmware's hand-written AVR code in simavr (firmware/tools/kernel_check): the multiplies of
firmware/src/avr/mul16.h against the C products they stand in for on random and edge-case operands, and the naked
UART RX/UDRE handlers of firmware/src/avr/uart.cpp against the byte stream they must deliver."""
from __future__ import annotations

import subprocess

from tooling import ROOT, require_tool


def test_avr_kernels_match_their_c_references():
    require_tool("avr-g++", "gcc-avr")
    require_tool("simavr", "simavr")
    require_tool("pkg-config", "pkg-config")
    r = subprocess.run(["sh", "firmware/tools/kernel_check/run.sh"], cwd=ROOT, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    lines = [ln for ln in r.stdout.splitlines() if "mismatching cases" in ln]
    assert [ln.split(":")[0] for ln in lines] == ["kernel_check", "uart_check"], r.stdout[-2000:]
    assert all(": 0 mismatching cases" in ln for ln in lines), r.stdout[-2000:]
