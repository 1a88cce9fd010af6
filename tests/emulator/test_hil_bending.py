"""HIL, the paper's bending test (0.1-0.5 MPa staircase) run by the unchanged `softgrip run` on the emulated board,
paced to real time as on hardware; the log and the plot are written and the staircase is in the log."""
from __future__ import annotations

import subprocess
import sys

import numpy as np

from tooling import ROOT
from hil import require_backend

from softgrip.emulator import Emulator
from softgrip.logs import read_log

STEPS = np.array([0.1e6, 0.2e6, 0.3e6, 0.4e6, 0.5e6])
HOLD = 4.0


def test_bending_test_through_softgrip_run(tmp_path):
    require_backend("avr")
    out = tmp_path / "bending.csv"
    with Emulator(backend="avr", speed="realtime") as emu:
        proc = subprocess.run([sys.executable, "-m", "softgrip", "--port", emu.port, "run", "bending_test",
                               "--plot", "-o", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=120)
        stats = emu.stats()
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert out.exists() and out.with_suffix(".png").exists()
    log = read_log(out)
    assert log.pressure.shape[1] == 4
    assert int(np.sum(log.gap)) == 0
    t = log.time - log.time[0]
    sp = log.setpoint[:, 0]
    means = []
    for target in STEPS:
        held = np.abs(sp - target) < 1.0
        assert held.any(), f"no {target / 1e6:.1f} MPa step in the log"
        window = held & (t > t[held][-1] - 1.0)          # the last second of each 4 s hold
        means.append(log.pressure[window].mean(axis=0))
    means = np.array(means)
    print("bending test, mean of the last second of each hold (kPa):\n" + str(np.round(means / 1e3, 1))
          + f"\nemulation ran at {stats.speed:.2f}x real time")
    # default rig (3/2 valves venting every 20 Hz PWM off-phase, the plant's estimated 3 L/min pump): four
    # fingers at 0.4-0.5 MPa ask more air than the pump gives at that back pressure, so the upper steps sag
    # (measured: 366-372 and 423-427 kPa); the lower three sit 3-4 % low, the default rig's PID offset with
    # 3/2 valves (see docs/emulator.md). The staircase must rise at every step and hold the lower three.
    assert np.all(np.diff(means, axis=0) > 0.05e6)
    assert np.all(np.abs(means[:3] - STEPS[:3, None]) <= 0.08 * STEPS[:3, None])
