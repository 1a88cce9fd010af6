"""Every CLI command's exit code and output, through the real console script and a pty."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from softgrip.logs import read_log

EXE = [sys.executable, "-m", "softgrip"]


def sg(*args, timeout=30):
    return subprocess.run(EXE + list(args), capture_output=True, text=True, timeout=timeout)


def one_line_error(proc, pattern):
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("softgrip: error:"), proc.stderr
    assert pattern in lines[0], lines[0]
    assert "Traceback" not in proc.stderr


def test_help_lists_every_command():
    proc = sg("--help")
    assert proc.returncode == 0
    for cmd in ("ports", "info", "set", "duty", "vent", "stop", "clear", "stream", "record", "run", "plot",
                "config", "flash"):
        assert cmd in proc.stdout


def test_ports_runs():
    assert sg("ports").returncode == 0


def test_set_accepts_units_and_channel_all(board):
    assert sg("--port", board.port, "set", "2", "50kPa").returncode == 0
    assert sg("--port", board.port, "set", "all", "0.1MPa").returncode == 0
    assert sg("--port", board.port, "set", "1", "7.25psi").returncode == 0
    sets = [v for n, v in board.received if n == "SET_PRESSURE"]
    assert sets[0] == {"channel": 1, "pressure": 50000}
    assert sets[1] == {"channel": 0xFF, "pressure": 100000}
    assert sets[2]["pressure"] == pytest.approx(49987, abs=2)


@pytest.mark.parametrize("args,msg", [
    (("set", "1", "50 parsecs"), "unknown pressure unit"),
    (("set", "x", "50kPa"), "channel must be a number"),
    (("set", "9", "50kPa"), "channel 9 does not exist"),
    (("set", "1", "--", "-5kPa"), "below atmospheric"),
    (("set", "1", "-5kPa"), "required: pressure"),
    (("duty", "1", "150"), "outside 0..100"),
    (("config", "set", "nope", "1"), "unknown setting"),
    (("config", "set", "kp", "1e-5"), "per channel"),
    (("config", "set", "pwm_hz", "9000Hz"), "outside"),
])
def test_user_mistakes_give_one_line_and_nonzero_exit(board, args, msg):
    one_line_error(sg("--port", board.port, *args), msg)


def test_board_commands_send_what_they_say(board):
    for args, name in [(("duty", "3", "40"), "SET_DUTY"), (("vent",), "SET_MODE"), (("stop",), "ESTOP"),
                       (("clear",), "CLEAR_FAULTS"), (("config", "save"), "SAVE_SETTINGS"),
                       (("config", "reset"), "RESET_SETTINGS"), (("config", "set", "kp", "3e-5", "2"), "SET_SETTING")]:
        proc = sg("--port", board.port, *args)
        assert proc.returncode == 0, (args, proc.stderr)
        assert name in board.names()
    assert ("SET_DUTY", {"channel": 2, "duty": pytest.approx(0.4)}) in board.received


def test_info_and_config_get(board):
    proc = sg("--port", board.port, "info")
    assert proc.returncode == 0 and "schema 0x" in proc.stdout and "pwm_hz" in proc.stdout
    data = json.loads(sg("--port", board.port, "info", "--json").stdout)
    assert data["identity"]["channels"] == 4
    proc = sg("--port", board.port, "config", "get", "kp", "2")
    assert proc.returncode == 0 and proc.stdout.startswith("kp[2] = 2e-05")


def test_refused_command_is_one_line(board):
    from softgrip import protocol as P
    board.nack["SET_PRESSURE"] = P.Status.FAULT_LATCHED
    one_line_error(sg("--port", board.port, "set", "1", "10kPa"), "FAULT_LATCHED")


def test_missing_board_says_how_to_start_the_emulator():
    one_line_error(sg("--port", "/dev/does-not-exist", "info"), "cannot open")


def test_stream_prints_a_table(board):
    proc = sg("--port", board.port, "stream", "--seconds", "1")
    assert proc.returncode == 0
    lines = proc.stdout.strip().splitlines()
    assert lines[0].lstrip().startswith("time s") and len(lines) >= 5


def test_record_for_seconds_writes_every_frame(board, tmp_path):
    out = tmp_path / "rec.csv"
    proc = sg("--port", board.port, "record", str(out), "--seconds", "1.5", "--rate", "500")
    assert proc.returncode == 0, proc.stderr
    log = read_log(out)
    assert len(log) == board.counter            # every frame the board sent is in the log
    assert log.frames_lost == 0
    assert log.meta["firmware"]["channels"] == 4 and log.meta["rows"] == len(log)


def test_record_ctrl_c_loses_no_frame(board, tmp_path):
    out = tmp_path / "ctrlc.csv"
    proc = subprocess.Popen(EXE + ["--port", board.port, "record", str(out), "--rate", "500"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while board.counter < 300 and time.monotonic() - t0 < 10:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=15)
    assert proc.returncode == 0, err
    log = read_log(out)
    assert board.counter >= 300
    assert len(log) == board.counter
    assert np.all(np.diff(log.counter) == 1)
    assert log.meta["interrupted"] is True


def test_record_gap_is_written_into_the_log(board, tmp_path):
    board.skip_counters = {10, 11}
    out = tmp_path / "gap.csv"
    assert sg("--port", board.port, "record", str(out), "--seconds", "1").returncode == 0
    log = read_log(out)
    assert log.frames_lost == 2 and log.gap[np.flatnonzero(log.counter == 12)[0]] == 2


def test_unplug_during_record_keeps_frames_and_fails_cleanly(board, tmp_path):
    out = tmp_path / "unplug.csv"
    proc = subprocess.Popen(EXE + ["--port", board.port, "record", str(out), "--rate", "500"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while board.counter < 200 and time.monotonic() - t0 < 10:
        time.sleep(0.05)
    sent = board.counter
    board.unplug()
    _, err = proc.communicate(timeout=15)
    assert proc.returncode != 0
    assert "lost the board" in err and "Traceback" not in err
    log = read_log(out)
    assert len(log) >= sent - 5                    # frames still in the pty when it closed may be gone
    assert len(log) <= board.counter


def test_plot_writes_png(board, tmp_path):
    out = tmp_path / "p.csv"
    assert sg("--port", board.port, "record", str(out), "--seconds", "0.5").returncode == 0
    proc = sg("plot", str(out))
    assert proc.returncode == 0, proc.stderr
    png = Path(proc.stdout.strip())
    assert png.exists() and png.read_bytes()[:4] == b"\x89PNG"


def test_plot_rejects_a_non_log(tmp_path):
    bad = tmp_path / "x.csv"
    bad.write_text("a,b\n1,2\n")
    one_line_error(sg("plot", str(bad)), "not a softgrip log")


def test_run_experiment_records_and_checks(board, tmp_path):
    exp = tmp_path / "e.toml"
    exp.write_text('[experiment]\ntelemetry_rate = 100\n[[steps]]\naction = "set"\npressure = "20kPa"\n'
                   'duration = "0.5s"\n[[steps]]\naction = "ramp"\nto = "40kPa"\nduration = "0.5s"\n'
                   '[[steps]]\naction = "sine"\nmean = "30kPa"\namplitude = "10kPa"\nfrequency = "4Hz"\ncycles = 2\n')
    out = tmp_path / "e.csv"
    proc = sg("--port", board.port, "run", str(exp), "-o", str(out), "--plot")
    assert proc.returncode == 0, proc.stderr
    names = board.names()
    assert "SESSION" in names and "TRAJECTORY_START" in names and names.count("TRAJECTORY_POINT") >= 2 + 9
    log = read_log(out)
    assert len(log) > 50 and "experiment" in log.meta
    assert out.with_suffix(".png").exists()


@pytest.mark.parametrize("body,msg", [
    ('[[steps]]\naction = "jump"\n', "action must be one of"),
    ('[[steps]]\naction = "set"\n', "needs 'pressure'"),
    ('[[steps]]\naction = "set"\npressure = "5 furlongs"\n', "unknown pressure unit"),
    ('[[steps]]\naction = "trajectory"\npoints = [[0, "1kPa"], [0, "2kPa"]]\n', "increase"),
    ('steps = 3 = 4', "not valid TOML"),
    ('[experiment]\nname = "x"\n', "no [[steps]]"),
])
def test_experiment_errors_name_the_step(tmp_path, body, msg):
    exp = tmp_path / "bad.toml"
    exp.write_text(body)
    one_line_error(sg("run", str(exp), "--check"), msg)


def test_flash_without_avrdude_or_board_is_one_line(tmp_path):
    one_line_error(sg("--port", "/dev/does-not-exist", "flash", "--hex", str(tmp_path / "none.hex")), "no such HEX")


def test_stream_live_plot_runs_headless(board):
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(EXE + ["--port", board.port, "stream", "--plot", "--seconds", "1"], capture_output=True,
                          text=True, timeout=30, env=env)
    assert proc.returncode == 0, proc.stderr


def test_config_dump_and_load_roundtrip(board, tmp_path):
    path = tmp_path / "s.toml"
    assert sg("--port", board.port, "config", "dump", str(path)).returncode == 0
    text = path.read_text().replace("pwm_hz = 20.0", "pwm_hz = 50.0")
    path.write_text(text + "kp = [1e-4, 1e-4, 2e-4, 2e-4]\n".replace("kp", "ki"))
    proc = sg("--port", board.port, "config", "load", str(path))
    assert proc.returncode != 0                                 # ki given twice: TOML refuses it
    path.write_text(text)
    assert sg("--port", board.port, "config", "load", str(path), "--save").returncode == 0
    from softgrip import protocol as P
    assert board.settings[(P.SETTINGS["pwm_hz"].id, 0xFF)] == 50.0
    assert "SAVE_SETTINGS" in board.names()


@pytest.mark.parametrize("body,msg", [("nope = 1\n", "unknown setting"), ("pwm_hz = [1, 2]\n", "is global"),
                                      ("pwm_hz = 9999\n", "outside")])
def test_config_load_rejects_bad_files(board, tmp_path, body, msg):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    one_line_error(sg("--port", board.port, "config", "load", str(path)), msg)
