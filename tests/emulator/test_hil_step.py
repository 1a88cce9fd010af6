"""HIL, control: a 0 -> 50 kPa PID step on each channel, judged against the plant's open-valve limit.

The default rig (3/2 valves straight onto a few millilitres, unregulated supply) cannot meet the targets:
every PWM off-phase vents the finger (docs/emulator.md gives the measured numbers; `python -m softgrip.bench`
prints them). The test runs the hold rig (rigs/hold-pair.toml: 2/2 pairs, 0.6 mm restrictor, regulated supply)
with its firmware settings, a fresh board per channel so every step starts from rest.
"""
from __future__ import annotations

import pytest

from hil import board

from softgrip.emulator import rigs
from softgrip.settings_file import apply_settings
from softgrip.emulator.step_response import run_step

SETPOINT = 50e3


@pytest.mark.parametrize("ch", [1, 2, 3, 4])
def test_step_meets_rise_overshoot_and_steady_error(ch):
    with board("avr", plant_config=rigs.plant_config("hold-pair")) as (emu, dev):
        apply_settings(dev, rigs.settings("hold-pair"))
        emu.wait_emulated(1.0)
        result = run_step(emu, dev, ch, SETPOINT, duration=4.0, steady=1.5)
        status = dev.status()
    m = result.metrics
    print(f"ch{ch}: rise {m.rise_time * 1e3:.0f} ms = {result.rise_ratio:.2f}x open-valve "
          f"{result.open_valve_rise * 1e3:.0f} ms, overshoot {100 * m.overshoot:.1f} %, "
          f"steady error {m.steady_error:+.0f} Pa, ripple {m.ripple:.0f} Pa")
    assert status.faults == 0
    assert result.rise_ratio <= 1.3
    assert m.overshoot <= 0.05
    assert abs(m.steady_error) <= 500.0
