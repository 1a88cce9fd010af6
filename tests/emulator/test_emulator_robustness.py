"""The emulator's own behaviour: a dying harness fails its caller cleanly; pacing follows the wall clock."""
from __future__ import annotations

import time

import pytest

from hil import require_backend

from softgrip.emulator import Emulator
from softgrip.errors import SoftgripError


def test_a_dead_harness_fails_the_caller_not_the_session():
    require_backend("native")
    with Emulator(backend="native", speed="max") as emu:
        emu.wait_emulated(0.05)
        emu.harness.proc.kill()                      # as a simavr abort would
        with pytest.raises(SoftgripError, match="emulator"):
            emu.wait_emulated(1.0, timeout=10)
        with pytest.raises(SoftgripError):
            emu.stats()


def test_realtime_pacing_tracks_the_wall_clock():
    require_backend("native")
    with Emulator(backend="native", speed="realtime") as emu:
        t0, e0 = time.monotonic(), emu.emulated_time
        time.sleep(1.0)
        ratio = (emu.emulated_time - e0) / (time.monotonic() - t0)
    assert 0.9 < ratio < 1.1


def test_speed_factor_paces_faster():
    require_backend("native")
    with Emulator(backend="native", speed=3) as emu:
        t0, e0 = time.monotonic(), emu.emulated_time
        time.sleep(1.0)
        ratio = (emu.emulated_time - e0) / (time.monotonic() - t0)
        emu.set_speed("max")                  # what the shared machine allows right now: the bound from below
        t1, e1 = time.monotonic(), emu.emulated_time
        time.sleep(0.5)
        ceiling = (emu.emulated_time - e1) / (time.monotonic() - t1)
    assert ratio < 3.3
    assert ratio > 0.9 * min(3.0, ceiling), f"paced {ratio:.2f}x, unpaced {ceiling:.2f}x"
