"""The device client against a scripted board on a real pty."""
import time

import numpy as np
import pytest

from softgrip import protocol as P
from softgrip.client import CommandRefused, Device, DeviceLost
from softgrip.errors import SoftgripError

from peer import ScriptedBoard


def test_identify_and_schema_handshake(board):
    with Device.open(board.port, timeout=3) as dev:
        assert dev.identity.schema_hash == P.SCHEMA_HASH
        assert dev.identity.channels == 4
        assert dev.identity.firmware_version == "0.1.0"


def test_no_request_is_sent_while_a_resetting_board_boots(board):
    board.announce = False                     # a board that never announces: the host must wait, then ask
    t0 = time.monotonic()
    with Device.open(board.port, boot_wait=0.5) as dev:
        assert dev.identity is not None
    first = board.received[0]
    assert first[0] == "IDENTIFY_REQUEST" and time.monotonic() - t0 >= 0.5


def test_schema_mismatch_is_refused_with_what_to_flash():
    b = ScriptedBoard(schema_hash=0xDEADBEEF)
    try:
        with pytest.raises(SoftgripError, match="softgrip flash"):
            Device.open(b.port, timeout=3)
    finally:
        b.close()


def test_no_firmware_answering_times_out_cleanly(board):
    board.silent["IDENTIFY_REQUEST"] = 100
    board.announce = False
    t0 = time.monotonic()
    with pytest.raises(SoftgripError, match="no softgrip firmware answered"):
        Device.open(board.port, timeout=1.0)
    assert time.monotonic() - t0 < 2.5


def test_ack_with_retry_after_a_lost_ack(board):
    with Device.open(board.port, timeout=3) as dev:
        board.silent["SET_PRESSURE"] = 2
        dev.set_pressure(2, 50e3)
        sent = [v for n, v in board.received if n == "SET_PRESSURE"]
        assert len(sent) == 3
        assert sent[-1] == {"channel": 1, "pressure": 50000}


def test_silence_gives_up_with_one_line_error(board):
    with Device.open(board.port, timeout=3) as dev:
        board.silent["SET_DUTY"] = 100
        with pytest.raises(SoftgripError, match="no answer from the board to SET_DUTY after 4 tries"):
            dev.set_duty(1, 0.5)


def test_nack_raises_command_refused_with_status(board):
    with Device.open(board.port, timeout=3) as dev:
        board.nack["SET_PRESSURE"] = P.Status.FAULT_LATCHED
        with pytest.raises(CommandRefused, match="FAULT_LATCHED") as info:
            dev.set_pressure(1, 10e3)
        assert info.value.status == P.Status.FAULT_LATCHED


def test_channel_and_setting_checks_happen_before_sending(board):
    with Device.open(board.port, timeout=3) as dev:
        n = len(board.received)
        with pytest.raises(SoftgripError, match="channel 5 does not exist"):
            dev.set_pressure(5, 1e3)
        with pytest.raises(SoftgripError, match="outside"):
            dev.set_setting("pwm_hz", 1e6)
        with pytest.raises(SoftgripError, match="unknown setting"):
            dev.get_setting("nope")
        assert len(board.received) == n


def test_settings_roundtrip(board):
    with Device.open(board.port, timeout=3) as dev:
        dev.set_setting("kp", 3e-5, ch=2)
        assert dev.get_setting("kp", 2) == pytest.approx(3e-5)
        assert dev.get_setting("pwm_hz") == pytest.approx(20.0)
        assert len(dev.settings()) == len(P.SETTINGS)


def test_telemetry_in_order_and_gaps_counted(board):
    board.skip_counters = {5, 6, 7}
    with Device.open(board.port, timeout=3) as dev:
        dev.set_telemetry_rate(500)
        got = []
        t0 = time.monotonic()
        while len(got) < 50 and time.monotonic() - t0 < 5:
            t = dev.read_telemetry(0.5)
            if t is not None:
                got.append(t)
        dev.set_telemetry_rate(0)
        counters = [t.counter for t in got]
        assert counters == sorted(counters)
        assert 5 not in counters and dev.gaps == 3
        assert got[0].pressure.shape == (4,)


def test_unplug_mid_stream_raises_device_lost(board):
    dev = Device.open(board.port, timeout=3)
    dev.set_telemetry_rate(200)
    assert dev.read_telemetry(1.0) is not None
    board.unplug()
    with pytest.raises(DeviceLost):
        for _ in range(200):
            dev.read_telemetry(0.05)
    with pytest.raises(DeviceLost):
        dev.set_pressure(1, 1e3)
    dev.close()


def test_session_sends_heartbeats(board):
    with Device.open(board.port, timeout=3) as dev:
        dev.start_session(heartbeat_period=0.02)
        time.sleep(0.3)
        assert board.names().count("HEARTBEAT") >= 5
        assert ("SESSION", {"open": 1}) in board.received
    assert board.received[-1] == ("SESSION", {"open": 0})


def test_trajectory_upload_checks_and_sends_points(board):
    with Device.open(board.port, timeout=3) as dev:
        with pytest.raises(SoftgripError, match="increase"):
            dev.load_trajectory(1, [0, 1, 1], [0, 1e3, 2e3])
        dev.load_trajectory(1, [0, 0.5, 1.0], [0, 20e3, 20e3])
        dev.start_trajectory([1, 3], loops=2)
        pts = [v for n, v in board.received if n == "TRAJECTORY_POINT"]
        assert [p["time"] for p in pts] == pytest.approx([0, 0.5, 1.0])
        assert board.received[-1] == ("TRAJECTORY_START", {"mask": 0b101, "loops": 2})


def test_subscribe_callback_and_reconnect(board):
    dev = Device.open(board.port, timeout=3)
    seen = []
    dev.subscribe(seen.append)
    dev.set_telemetry_rate(200)
    time.sleep(0.3)
    dev.set_telemetry_rate(0)
    assert len(seen) >= 20
    dev2 = dev.reconnect(timeout=3)
    try:
        assert dev2.identity.channels == 4
    finally:
        dev2.close()


def test_garbage_between_frames_does_not_disturb_commands(board):
    with Device.open(board.port, timeout=3) as dev:
        board.write(b"\x55" * 300 + b"\x00" + b"\x02\xff\xff\x00")
        dev.set_pressure(1, 30e3)
        assert dev.decoder.errors >= 1


def test_recorder_writes_the_frames_it_took_before_ctrl_c_acts(board, tmp_path):
    # Ctrl-C while pump() holds frames taken from the queue: they are written first, then KeyboardInterrupt.
    import os
    import signal

    from softgrip.logs import read_log
    from softgrip.recording import Recorder, _ctrl_c_after

    reached = []
    with pytest.raises(KeyboardInterrupt):
        with _ctrl_c_after():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)
            reached.append(True)                     # the signal waited for the block
    with Device.open(board.port) as dev:
        rec = Recorder(dev, tmp_path / "r.csv", 200.0)
        while rec.frames < 20:
            rec.pump(0.1)
        dev.read_telemetry = lambda timeout: (os.kill(os.getpid(), signal.SIGINT), Device.read_telemetry(dev, timeout))[1]
        with pytest.raises(KeyboardInterrupt):
            rec.pump(0.1)
        taken = rec.frames
        rec.close(interrupted=True)
    assert reached and taken > 20
    log = read_log(tmp_path / "r.csv")
    assert len(log) == rec.frames and np.all(np.diff(log.counter) == 1)
