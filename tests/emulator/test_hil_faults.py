"""HIL, fault injection: each plant fault reaches the firmware's measurements through the emulated board."""
from __future__ import annotations

import numpy as np
import pytest

from hil import board, mode_of, telemetry_after

from softgrip import protocol as P
from softgrip.emulator import rigs
from softgrip.settings_file import apply_settings


# Channel 1 pressure after 0.6 s of open-loop full duty from rest on a fresh board: (firmware's reading,
# the plant's true finger pressure).
def fill(fault=None, **params) -> tuple[float, float]:
    with board("native") as (emu, dev):
        dev.set_telemetry_rate(100)
        emu.wait_emulated(0.2)
        if fault:
            emu.inject_fault(fault, **params)
        dev.set_duty(1, 1.0)
        reading = float(telemetry_after(emu, dev, 0.6).pressure[0])
        truth = emu.call(lambda: float(emu.driver.output.pressure[0]))
        return reading, truth


@pytest.fixture(scope="module")
def healthy() -> tuple[float, float]:
    return fill()


@pytest.fixture(scope="module")
def filled():
    with board("native") as (emu, dev):
        dev.set_telemetry_rate(100)
        yield emu, dev, None


@pytest.mark.parametrize("fault, params, low, high", [
    ("leak", {"channel": 1, "conductance": 0.3e-9}, 0.3, 0.97),
    ("pump_failure", {}, -0.05, 0.1),
    ("valve_stuck_shut", {"channel": 1}, -0.05, 0.1),
])
def test_fault_slows_or_stops_the_fill(healthy, fault, params, low, high):
    assert healthy[0] > 30e3
    reading, _ = fill(fault, **params)
    assert low * healthy[0] <= reading <= high * healthy[0], (fault, reading, healthy)


def test_blocked_tube_starves_the_finger(healthy):
    _, truth = fill("blocked_tube", channel=1, fraction=0.01)   # 1 % of the tube's conductance left
    assert truth <= 0.6 * healthy[1], (truth, healthy)


def test_valve_stuck_open_fills_a_venting_channel(filled):
    emu, dev, _ = filled
    emu.inject_fault("valve_stuck_open", channel=3)
    dev.set_duty(1, 1.0)                       # channel 1 runs the pump; channel 3 is in VENT
    tel = telemetry_after(emu, dev, 0.8)
    dev.vent()
    emu.clear_faults()
    assert mode_of(tel, 3) == int(P.Mode.VENT)
    assert tel.pressure[2] > 20e3


def test_supply_sag_is_a_ratiometric_gain_error():
    # the hold rig holds a pressure with its valves shut, so the loop settles on the (wrong) reading
    with board("native", plant_config=rigs.plant_config("hold-pair")) as (emu, dev):
        apply_settings(dev, rigs.settings("hold-pair"))
        dev.set_telemetry_rate(100)
        at_rest = float(telemetry_after(emu, dev, 0.3).pressure[1])
        emu.inject_fault("supply_sag", vcc=4.5, pump=1.0)
        sagged_rest = float(telemetry_after(emu, dev, 0.3).pressure[1])
        dev.set_pressure(2, 100e3)
        emu.wait_emulated(2.5)
        emu.start_trace()
        emu.wait_emulated(0.5)
        _, p = emu.stop_trace()
    # the sensors' output scales with their 4.5 V supply, the ADC reference stays at the board's 5 V:
    # reading = 0.9 * p + 0.04 * (4.5 - 5) V / (5 V * slope), so the loop holds the truth at (100 kPa - shift) / 0.9
    shift = 0.04 * (4.5 - 5.0) / (5.0 * 1.2858e-6)
    assert at_rest == pytest.approx(0.0, abs=800)
    assert sagged_rest == pytest.approx(shift, abs=800)
    assert float(p[:, 1].mean()) == pytest.approx((100e3 - shift) / 0.9, rel=0.015)


def test_link_lost_fault_drops_host_bytes(filled):
    emu, dev, _ = filled
    emu.inject_fault("link_lost")
    before = emu.stats().host_bytes_dropped
    with pytest.raises(Exception):
        dev.set_pressure(1, 10e3)              # nothing reaches the board: no ACK
    assert emu.stats().host_bytes_dropped > before
    emu.clear_faults()
    dev.vent()
    assert np.isfinite(telemetry_after(emu, dev, 0.05).pressure).all()
