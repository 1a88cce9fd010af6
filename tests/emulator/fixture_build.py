"""Builds the tiny fixture firmware (tests/emulator/fixtures/fixture.c) with avr-gcc for the harness tests."""
from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FIXTURE_SRC = Path(__file__).resolve().parent / "fixtures" / "fixture.c"


# Compiles the fixture to an ELF in out_dir and returns its path.
def build_fixture(out_dir: Path, avr_gcc: str) -> Path:
    elf = out_dir / "fixture.elf"
    subprocess.run([avr_gcc, "-mmcu=atmega2560", "-Os", "-DF_CPU=16000000UL", "-o", str(elf), str(FIXTURE_SRC)],
                   check=True, capture_output=True, text=True)
    return elf


# Builds the emulator harnesses with make and returns the build directory.
def build_harness(target: str = "harness-avr") -> Path:
    subprocess.run(["make", "-s", target], cwd=ROOT, check=True, capture_output=True, text=True)
    return ROOT / "build" / "emulator"
