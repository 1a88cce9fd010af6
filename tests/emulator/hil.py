"""Helpers of the hardware-in-the-loop suite: start an emulated board, talk to it with the real client."""
from __future__ import annotations

import contextlib
import os
from pathlib import Path

import numpy as np
import pytest

from tooling import require_tool

from softgrip import protocol as P
from softgrip.client import Device
from softgrip.emulator import Emulator
from softgrip.emulator.backends import make

F_CPU = 16_000_000


# Skips (or fails in CI) when the tools a backend needs are missing; builds what the backend runs.
def require_backend(backend: str) -> None:
    if backend == "avr":
        require_tool("avr-g++", "gcc-avr")
        require_simavr()
        make("firmware")
        make("harness-avr")
    else:
        require_tool("g++", "g++")
        make("harness-native")


# Skips (fails in CI) when simavr's library and headers (Debian libsimavr-dev) are missing.
def require_simavr() -> None:
    from softgrip.emulator.backends import simavr_available
    if not Path("/usr/include/simavr/sim_avr.h").exists() or not simavr_available():
        message = "simavr headers not found: install the Debian packages simavr libsimavr-dev"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)


# Skips (fails in CI) when Debian's arduino-core-avr bootloader image is missing.
def require_bootloader() -> None:
    from softgrip.emulator.backends import bootloader_hex
    from softgrip.errors import SoftgripError
    try:
        bootloader_hex()
    except SoftgripError as exc:
        if os.environ.get("CI"):
            pytest.fail(str(exc))
        pytest.skip(str(exc))


# An emulated board and a Device connected to it through the pty (auto-reset on open).
@contextlib.contextmanager
def board(backend: str = "avr", speed="max", clear=True, **kw):
    require_backend(backend)
    with Emulator(backend=backend, speed=speed, **kw) as emu:
        with Device.open(emu.port, timeout=30) as dev:
            if clear:
                dev.clear_faults()         # a fresh EEPROM reports SETTINGS_DEFAULTED (informational)
            yield emu, dev


# Sets a per-channel setting on every channel.
def set_all(dev: Device, name: str, value: float) -> None:
    if P.SETTINGS[name].per_channel:
        for ch in range(1, dev.channels + 1):
            dev.set_setting(name, value, ch)
    else:
        dev.set_setting(name, value)


# The latest telemetry frame after `seconds` of emulated time (draining the queue).
def telemetry_after(emu: Emulator, dev: Device, seconds: float):
    dev.drain_telemetry()
    emu.wait_emulated(seconds)
    frames = dev.drain_telemetry()
    while not frames:
        emu.wait_emulated(0.01)
        frames = dev.drain_telemetry()
    return frames[-1]


# Emulated times (s) and PORTA values of the recorded valve edges.
def valve_edges(edges) -> tuple[np.ndarray, np.ndarray]:
    a = [(c / F_CPU, v) for c, kind, v in edges if kind == "A"]
    return np.array([t for t, _ in a]), np.array([v for _, v in a], dtype=int)


def mode_of(tel, ch: int) -> int:
    return int(tel.mode[ch - 1])


def has_fault(bits: int, fault: P.Fault) -> bool:
    return bool(bits >> int(fault) & 1)

