"""The hand-written AVR kernels (firmware/src/avr/*: PID, rate-limited and trajectory PID, coils, sensor filter)
against their C references in the core, both built for the AVR and compared in simavr on random and edge-case
inputs (firmware/tools/kernel_check). The native tests run the references; this ties the two together."""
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
    assert "mismatch" in r.stdout.lower(), r.stdout[-2000:]
