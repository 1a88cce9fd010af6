"""`softgrip emulate` in one process, the unchanged `softgrip` CLI against its pty in another."""
from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from tooling import ROOT
from hil import require_backend


# Runs the softgrip CLI; returns the finished process.
def softgrip(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "softgrip", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("backend", ["avr", "native"])
def test_emulate_prints_the_port_and_the_cli_drives_it(backend, tmp_path):
    require_backend(backend)
    link = tmp_path / "softgrip-board"
    emu = subprocess.Popen([sys.executable, "-m", "softgrip", "emulate", "--backend", backend, "--speed", "max",
                            "--link", str(link)], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = emu.stdout.readline()
        assert " on /dev/pts/" in line, line + emu.stderr.read()
        port = line.split(" on ", 1)[1].split()[0]
        assert os.path.realpath(link) == port
        info = softgrip("--port", str(link), "info")
        assert info.returncode == 0, info.stderr
        assert "schema" in info.stdout and "4 channels" in info.stdout
        setp = softgrip("--port", port, "set", "1", "50kPa")
        assert setp.returncode == 0, setp.stderr
        bad = softgrip("--port", port, "set", "9", "50kPa")
        assert bad.returncode != 0 and bad.stderr.startswith("softgrip: error:")
        assert "Traceback" not in bad.stderr
    finally:
        emu.send_signal(signal.SIGINT)
        try:
            rc = emu.wait(timeout=20)
        finally:
            if emu.poll() is None:
                emu.kill()
            emu.stdout.close()
            emu.stderr.close()
    assert rc == 0
    assert not os.path.lexists(link)                 # the link is removed on exit


def test_emulate_rejects_an_unknown_fault_in_one_line():
    proc = softgrip("emulate", "--fault", "gremlins:2")
    assert proc.returncode == 2
    assert proc.stderr.strip().startswith("softgrip: error: unknown fault 'gremlins'")
    assert len(proc.stderr.strip().splitlines()) == 1


def test_emulate_rejects_a_bad_speed_in_one_line():
    proc = softgrip("emulate", "--speed", "warp")
    assert proc.returncode == 2
    assert "speed must be realtime, max or a factor" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_emulate_rejects_a_fault_on_a_missing_channel_in_one_line():
    require_backend("native")
    proc = softgrip("emulate", "--backend", "native", "--fault", "leak:9")
    assert proc.returncode == 2
    assert proc.stderr.startswith("softgrip: error: fault leak:")
    assert "Traceback" not in proc.stderr


def test_emulate_rejects_a_missing_plant_file_in_one_line(tmp_path):
    proc = softgrip("emulate", "--backend", "native", "--plant", str(tmp_path / "nope.toml"))
    assert proc.returncode == 2
    assert proc.stderr.startswith("softgrip: error: plant config")
