"""The simavr harness against a tiny fixture firmware: UART both ways, pins, pump duty, ADC, e-stop, EEPROM, reset."""
from __future__ import annotations

import pytest

from tooling import require_tool
from fixture_build import build_fixture, build_harness
from hil import require_simavr

from softgrip.emulator.lockstep import F_CPU, Harness

MS = F_CPU // 1000


@pytest.fixture(scope="module")
def harness(tmp_path_factory):
    require_tool("avr-gcc", "gcc-avr")
    require_simavr()
    elf = build_fixture(tmp_path_factory.mktemp("fixture"), "avr-gcc")
    h = Harness([str(build_harness("harness-avr") / "softgrip-avr-harness"), str(elf)])
    h.set_vref(5.0)
    h.advance(5 * MS)
    yield h
    h.close()


# Sends bytes, runs for ms milliseconds and returns what the MCU transmitted.
def exchange(h: Harness, data: bytes, ms: int = 3) -> bytes:
    h.uart_in(data)
    out = bytearray()
    for _ in range(ms):
        out += h.advance(MS).uart
    return bytes(out)


def test_uart_echo_both_ways(harness):
    assert exchange(harness, b"hello\x00\x0a\x0d\x7f") == b"hello\x00\x0a\x0d\x7f"


def test_adc_reads_fed_voltage_with_1024_scale(harness):
    harness.set_analog(0, 2.5)
    harness.set_analog(1, 1.0)
    harness.advance(2 * MS)
    raw = exchange(harness, b"\x80")
    adc0, adc1 = raw[0] | raw[1] << 8, raw[2] | raw[3] << 8
    assert adc0 == 512          # round(2.5 V * 1024 / 5 V) (simavr alone would give 511)
    assert adc1 == 205          # round(204.8): the ideal transfer has its first transition at 0.5 LSB
    harness.set_vref(4.5)       # supply sag: the same input reads higher against a lower reference
    harness.advance(2 * MS)
    raw = exchange(harness, b"\x80")
    assert raw[0] | raw[1] << 8 == round(2.5 * 1024 / 4.5)
    harness.set_vref(5.0)


def test_valve_pin_edges_have_cycle_stamps(harness):
    edges = []
    for _ in range(45):
        edges += [e for e in harness.advance(MS).edges if e[1] == "A"]
    assert len(edges) >= 4
    gaps = {b[0] - a[0] for a, b in zip(edges, edges[1:])}
    assert all(abs(g - 10 * MS) < 200 for g in gaps), gaps   # PA0 toggles every 10 ticks of 1 ms


def test_pump_duty_from_timer2_and_led(tmp_path):
    require_tool("avr-gcc", "gcc-avr")
    require_simavr()
    elf = build_fixture(tmp_path, "avr-gcc")
    h = Harness([str(build_harness("harness-avr") / "softgrip-avr-harness"), str(elf)])
    try:
        edges = h.advance(2 * MS).edges
    finally:
        h.close()
    pump = [v for _, kind, v in edges if kind == "M"]
    led = [v for _, kind, v in edges if kind == "B"]
    assert pump[-1] == (64 * 65535) // 256       # OCR2A = 63 in fast PWM: 64/256
    assert led[-1] == 0x80


def test_estop_input_level(harness):
    assert exchange(harness, b"\x82") == b"\x01"
    harness.set_estop(True)
    assert exchange(harness, b"\x82") == b"\x00"
    harness.set_estop(False)
    assert exchange(harness, b"\x82") == b"\x01"


def test_reset_cause_and_eeprom_survive_reset(harness):
    first = exchange(harness, b"\x83")[0]
    harness.reset(mcusr=2)
    harness.advance(2 * MS)
    assert exchange(harness, b"\x81") == b"\x02"                 # external reset, as the DTR auto-reset
    assert exchange(harness, b"\x83")[0] == (first + 1) & 0xFF   # EEPROM kept across the reset
    harness.eeprom_write(0, b"\x42")
    assert harness.eeprom_read(0, 1) == b"\x42"
    assert exchange(harness, b"\x83")[0] == 0x42


def test_tick_instrument_counts_gpior0_marker(harness):
    before = harness.stats()
    harness.advance(20 * MS)
    after = harness.stats()
    assert 19 <= after.ticks - before.ticks <= 21
    mean = (after.tick_sum - before.tick_sum) / (after.ticks - before.ticks)
    assert 20 < mean < 400                           # a counter, a toggle and an ADC hand-over
    assert after.tick_max >= mean
    assert after.uart_cycles_per_byte == 640          # 10 bits at 250000 Bd, not simavr's 11 at 125000


def test_receiver_overrun_is_emulated(harness):
    before = harness.stats()
    echoed = exchange(harness, b"\x86" + b"a" * 40, ms=8)
    after = harness.stats()
    assert echoed == b"aaa"                               # 2-byte FIFO + shift register survive the stall
    assert after.rx_overruns - before.rx_overruns == 37
