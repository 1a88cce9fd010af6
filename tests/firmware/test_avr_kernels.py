"""The firmware's hand-written AVR multiplies (firmware/src/avr/mul16.h) against the C products they stand in for,
both built for the AVR and compared in simavr on random and edge-case operands (firmware/tools/kernel_check)."""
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
    assert "0 mismatching cases" in r.stdout, r.stdout[-2000:]
