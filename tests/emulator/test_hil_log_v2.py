"""HIL, logs: `softgrip record` on an emulated 2/2-pair board writes log format 2 with the exhaust-valve duty
the firmware commands; a 3/2 board's log has no exhaust column."""
from __future__ import annotations

import numpy as np

from hil import board

from softgrip.emulator import rigs
from softgrip.logs import read_log
from softgrip.recording import Recorder
from softgrip.settings_file import apply_settings


def _record(emu, dev, path, steps):
    with Recorder(dev, path, 200.0) as rec:
        for pa, seconds in steps:
            if pa is None:
                dev.set_duty(1, 0.3)                     # open loop: the pair acts as one 3/2 valve
            else:
                dev.set_pressure(1, pa)
            emu.wait_emulated(seconds)
            rec.pump(0.0)
        rec.pump(0.2)
    return read_log(path)


def test_hold_pair_log_carries_the_exhaust_duty(tmp_path):
    with board("native", plant_config=rigs.plant_config("hold-pair")) as (emu, dev):
        apply_settings(dev, rigs.settings("hold-pair"))
        emu.wait_emulated(0.5)
        log = _record(emu, dev, tmp_path / "pair.csv", [(60e3, 1.5), (20e3, 1.5), (None, 0.3)])
    assert log.format_version == 2 and log.exhaust_duty is not None and len(log) > 200
    ex, duty = log.exhaust_duty[:, 0], log.duty[:, 0]
    assert np.all((ex >= 0) & (ex <= 1))
    closed = log.mode[:, 0] == 3
    assert np.all(ex[closed & (duty > 0)] == 0)          # PID filling: the exhaust stays sealed
    down = (log.setpoint[:, 0] < 30e3) & (log.pressure[:, 0] > 30e3)
    assert down.any() and ex[down].max() > 0.05         # stepping down: the controller opens the exhaust
    assert np.all(log.exhaust_duty[:, 1:][log.mode[:, 1:] == 0] == 1.0)   # vented channels: exhaust open
    open_loop = log.mode[:, 0] == 1
    assert open_loop.any() and np.allclose(ex[open_loop], 1.0 - duty[open_loop]) and np.allclose(duty[open_loop], 0.3)


def test_3_2_board_log_has_no_exhaust_column(tmp_path):
    with board("native") as (emu, dev):
        log = _record(emu, dev, tmp_path / "plain.csv", [(30e3, 0.5)])
    assert log.format_version == 2 and log.exhaust_duty is None and len(log) > 50
