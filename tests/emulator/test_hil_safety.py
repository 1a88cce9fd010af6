"""HIL, safety: link lost, overpressure trip, sensor fault, e-stop input and command — on the firmware binary in
simavr and on the native build of the same core."""
from __future__ import annotations

import pytest

from hil import board, has_fault, mode_of, set_all, telemetry_after, valve_edges

from softgrip import protocol as P
from softgrip.client import CommandRefused

VENT = int(P.Mode.VENT)
PID = int(P.Mode.PID)


@pytest.fixture(params=["avr", "native"])
def emulated_board(request):
    with board(request.param) as (emu, dev):
        dev.set_telemetry_rate(100)
        yield emu, dev


# All four channels regulating at 30 kPa (valves switching), ready for a fault.
def regulate_all(emu, dev, pa: float = 30000):
    dev.set_pressure("all", pa)
    tel = telemetry_after(emu, dev, 0.6)
    assert all(mode_of(tel, ch) == PID for ch in range(1, 5))
    return tel


def test_link_lost_vents_every_channel_within_timeout(emulated_board):
    emu, dev = emulated_board
    timeout = dev.get_setting("link_timeout")
    dev.start_session(heartbeat_period=0.01)   # wall seconds; at --speed max the board sees them a few times apart
    regulate_all(emu, dev)
    emu.start_recording()
    emu.inject_fault("link_lost")
    emu.wait_emulated(timeout + 0.3)
    edges = emu.stop_recording()
    last_host = emu.driver.last_host_cycle / 16e6
    emu.clear_faults()
    t, porta = valve_edges(edges)
    assert len(t) and porta[-1] == 0                  # every supply valve released: all fingers to exhaust
    vented_at = t[-1]
    assert vented_at - last_host <= timeout + 0.050, (vented_at - last_host, timeout)
    tel = telemetry_after(emu, dev, 0.05)
    assert has_fault(tel.faults, P.Fault.LINK_LOST)
    assert all(mode_of(tel, ch) == VENT for ch in range(1, 5))
    with pytest.raises(CommandRefused):
        dev.set_pressure(1, 10000)                     # latched until cleared
    dev.clear_faults()
    dev.set_pressure(1, 10000)


def test_overpressure_trip_latches(emulated_board):
    emu, dev = emulated_board
    dev.set_setting("p_trip", 25000, 3)
    dev.set_pressure(3, 40000)                         # p_max is higher: the channel will pass its trip pressure
    tel = telemetry_after(emu, dev, 1.0)
    assert has_fault(tel.faults, P.Fault.OVERPRESSURE)
    assert all(mode_of(tel, ch) == VENT for ch in range(1, 5))
    assert tel.channel_faults[2] >> int(P.ChannelFault.OVERPRESSURE) & 1
    tel = telemetry_after(emu, dev, 0.5)               # pressure has fallen: still latched
    assert tel.pressure[2] < 25000
    assert has_fault(tel.faults, P.Fault.OVERPRESSURE)
    with pytest.raises(CommandRefused):
        dev.set_pressure(1, 10000)
    with pytest.raises(CommandRefused):
        dev.set_setting("p_trip", 620000, 3)
    dev.clear_faults()
    assert not has_fault(telemetry_after(emu, dev, 0.05).faults, P.Fault.OVERPRESSURE)
    dev.set_setting("p_trip", 620000, 3)


def test_sensor_fault_vents_its_channel(emulated_board):
    emu, dev = emulated_board
    regulate_all(emu, dev)
    emu.inject_fault("sensor_open", channel=2)
    tel = telemetry_after(emu, dev, 0.3)
    assert has_fault(tel.faults, P.Fault.SENSOR)
    assert tel.channel_faults[1] >> int(P.ChannelFault.SENSOR_LOW) & 1
    assert mode_of(tel, 2) == VENT
    assert mode_of(tel, 1) == PID                      # only its own channel vents
    emu.start_recording()
    emu.wait_emulated(0.3)
    t, porta = valve_edges(emu.stop_recording())
    assert all(v & 0b10 == 0 for v in porta)           # channel 2's supply valve stays released
    emu.clear_faults()
    emu.inject_fault("sensor_short", channel=4)
    tel = telemetry_after(emu, dev, 0.3)
    assert tel.channel_faults[3] >> int(P.ChannelFault.SENSOR_HIGH) & 1
    assert mode_of(tel, 4) == VENT


def test_estop_input_latches_until_cleared(emulated_board):
    emu, dev = emulated_board
    regulate_all(emu, dev)
    emu.set_estop(True)
    tel = telemetry_after(emu, dev, 0.1)
    assert has_fault(tel.faults, P.Fault.ESTOP_INPUT)
    assert all(mode_of(tel, ch) == VENT for ch in range(1, 5))
    emu.set_estop(False)
    tel = telemetry_after(emu, dev, 0.1)
    assert has_fault(tel.faults, P.Fault.ESTOP_INPUT)  # released, still latched
    with pytest.raises(CommandRefused):
        dev.set_pressure(1, 10000)
    dev.clear_faults()
    assert not has_fault(telemetry_after(emu, dev, 0.05).faults, P.Fault.ESTOP_INPUT)
    dev.set_pressure(1, 10000)


def test_estop_input_held_cannot_be_cleared(emulated_board):
    emu, dev = emulated_board
    emu.set_estop(True)
    emu.wait_emulated(0.05)
    with pytest.raises(CommandRefused):
        dev.clear_faults()                             # the cause is still there
    emu.set_estop(False)
    emu.wait_emulated(0.05)
    dev.clear_faults()


def test_estop_command_latches_until_cleared(emulated_board):
    emu, dev = emulated_board
    regulate_all(emu, dev)
    dev.estop()
    tel = telemetry_after(emu, dev, 0.05)
    assert has_fault(tel.faults, P.Fault.ESTOP_COMMAND)
    assert all(mode_of(tel, ch) == VENT for ch in range(1, 5))
    assert not tel.flags >> int(P.Flag.PUMP_ON) & 1
    with pytest.raises(CommandRefused):
        dev.set_duty(1, 0.5)
    tel = telemetry_after(emu, dev, 0.3)
    assert has_fault(tel.faults, P.Fault.ESTOP_COMMAND)
    dev.clear_faults()
    dev.set_duty(1, 0.5)
    assert mode_of(telemetry_after(emu, dev, 0.05), 1) == int(P.Mode.DUTY)


def test_settings_helper_sets_every_channel(emulated_board):
    emu, dev = emulated_board
    set_all(dev, "band", 3000)
    assert [dev.get_setting("band", ch) for ch in range(1, 5)] == [3000] * 4
