"""The batched lockstep (the plant kernel inside the harness, 'L' in lockstep.h) against the step-by-step driver:
the same firmware, plant and seed give bit-identical plant states, sensor readings, traces, output edges and UART
traffic."""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest

from hil import require_backend

from softgrip import protocol as P
from softgrip.emulator import rigs
from softgrip.emulator.backends import harness_command
from softgrip.emulator.driver import LockstepDriver
from softgrip.emulator.lockstep import Harness
from softgrip.plant import Plant, PlantConfig

COMMANDS = [("CLEAR_FAULTS", {}), ("SET_PRESSURE", {"channel": P.CHANNEL_ALL, "pressure": 30000}),
            ("SET_TELEMETRY", {"rate": 500})]


# Runs 0.1 s step by step (boot), sends the commands, then `steps` more steps in batches of `batch` (1: one
# ordinary step at a time); returns what the run produced.
def _run(backend: str, cfg: PlantConfig, batch: int, steps: int = 600, fault: tuple | None = None) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        h = Harness(harness_command(backend, eeprom_file=Path(tmp) / "eeprom.bin"))
        try:
            plant = Plant(cfg)
            if fault:
                plant.inject_fault(fault[0], channel=fault[1])
            driver = LockstepDriver(h, plant, plant.n, None, step_us=1000.0, speed=None,
                                    exhaust_pairs=cfg.valve.kind == "2/2")
            for _ in range(100):
                driver.step()
            for seq, (name, values) in enumerate(COMMANDS, 1):
                h.uart_in(P.encode_frame(seq, P.MESSAGES[name].id, P.encode_payload(name, **values)))
            driver.history = []
            driver.trace = []
            done = 0
            while done < steps:
                done += driver.run(min(batch, steps - done)) if batch > 1 else (driver.step() or 1)
            return {"S": plant.S.copy(), "GS": plant.GS.copy(), "volts": driver.output.sensor_volts.copy(),
                    "supply": driver.output.supply_volts, "edges": list(driver.history),
                    "bytes": driver.counters.mcu_bytes_out, "cycle": h.cycle, "steps": driver.counters.steps,
                    "batched": driver.can_batch(), "trace": driver.trace}
        finally:
            h.close()


@pytest.mark.parametrize("backend,rig,fault", [("native", None, None), ("avr", None, None),
                                               ("native", "hold-pair", None), ("avr", "hold-pair", None),
                                               ("native", None, ("leak", 2)), ("native", None, ("supply_sag", None))])
def test_batches_match_single_steps(backend, rig, fault):
    require_backend(backend)
    cfg = rigs.plant_config(rig) if rig else PlantConfig()
    one, many = _run(backend, cfg, 1, fault=fault), _run(backend, cfg, 37, fault=fault)
    assert many["batched"]
    assert one["bytes"] > 5000, "telemetry flowed"           # 0.6 s at 500 frames/s
    assert len(one["edges"]) > 10, "the valves switched"
    assert one["cycle"] == many["cycle"] and one["steps"] == many["steps"]
    assert one["edges"] == many["edges"]
    assert one["bytes"] == many["bytes"]
    np.testing.assert_array_equal(one["S"], many["S"])
    np.testing.assert_array_equal(one["GS"], many["GS"])
    np.testing.assert_array_equal(one["volts"], many["volts"])
    np.testing.assert_equal(one["supply"], many["supply"])
    assert len(one["trace"]) == len(many["trace"]) == 600      # every step's true pressures and angles
    for a, b in zip(one["trace"], many["trace"]):
        assert a[0] == b[0]
        np.testing.assert_array_equal(a[1], b[1])
        np.testing.assert_array_equal(a[2], b[2])


def test_a_plant_effect_in_python_runs_step_by_step():
    require_backend("native")
    cfg = PlantConfig()
    with tempfile.TemporaryDirectory() as tmp:
        h = Harness(harness_command("native", eeprom_file=Path(tmp) / "eeprom.bin"))
        try:
            plant = Plant(cfg)
            plant.inject_fault("sensor_open", channel=1)        # acts on the outputs, in Python
            driver = LockstepDriver(h, plant, plant.n, None, step_us=1000.0, speed=None)
            assert not driver.can_batch()
            assert driver.run(10) == 1
        finally:
            h.close()


def test_batch_length_follows_pacing_waiters_and_host_traffic():
    import os
    from softgrip.emulator.pty_port import PtyPort
    require_backend("native")
    with tempfile.TemporaryDirectory() as tmp:
        h = Harness(harness_command("native", eeprom_file=Path(tmp) / "eeprom.bin"))
        port = PtyPort()
        try:
            driver = LockstepDriver(h, Plant(PlantConfig()), 4, port, step_us=1000.0, speed=None)
            assert driver.batch_steps() == 50                       # 50 ms unpaced
            assert driver.batch_steps(until_cycle=h.cycle + 3 * 16000 + 1) == 4   # never past a waiter
            driver.speed = 1.0
            assert driver.batch_steps() == 4                        # 4 ms paced
            fd = os.open(port.path, os.O_RDWR | os.O_NOCTTY)
            try:
                driver.step()                                        # sees the open (and flushes stale bytes)
                os.write(fd, b"\x01\x02\x00")
                for _ in range(20):
                    driver.step()
                    if driver.counters.host_bytes_in:
                        break
                assert driver.counters.host_bytes_in == 3
                assert driver.batch_steps() == 1                    # the host is talking: single steps
            finally:
                os.close(fd)
        finally:
            h.close()
            port.close()
