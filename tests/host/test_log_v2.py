"""Log format version 2: exhaust-valve columns, duty_logged, per-channel settings; version 1 still reads."""
import json

import numpy as np
import pytest

from softgrip.errors import SoftgripError
from softgrip.logs import FORMAT_VERSION, LogWriter, channel_setting, columns, read_log
from softgrip.protocol import encode_payload
from softgrip.protocol.telemetry import TelemetryDecoder

V1_CSV = ("time_s,counter,ch1_pressure_Pa,ch1_setpoint_Pa,ch1_duty,ch1_mode,ch1_faults,faults,flags,pump,"
          "supply_Pa,gap\n12.004,2401,49984,50016,0.3125,3,0,0,3,1,0,0\n12.009,2402,50016,50016,0.3075,3,0,0,3,1,0,0\n")


def _frames(n):
    dec = TelemetryDecoder()
    return [dec.decode(encode_payload("TELEMETRY", counter=c, time=c * 0.005, flags=1, faults=0, supply=0,
                                      rx_errors=0, pressure=[1000.0, 2000.0], setpoint=[0.0, 0.0],
                                      duty=[-0.25, 0.5], mode_fault=[3 << 5, 3 << 5]))
            for c in range(n)]


def test_version_1_log_still_reads(tmp_path):
    path = tmp_path / "v1.csv"
    path.write_text(V1_CSV)
    (tmp_path / "v1.csv.json").write_text(json.dumps({"format": "softgrip-log", "format_version": 1, "channels": 1,
                                                      "settings": {"min_pulse": [0.004], "pwm_hz": 20.0}}))
    log = read_log(path)
    assert log.format_version == 1 and log.exhaust_duty is None and log.duty_logged == "commanded"
    assert log.duty[1, 0] == pytest.approx(0.3075) and log.setting("min_pulse", 1) == 0.004


def test_writer_writes_version_2_with_exhaust_columns(tmp_path):
    path = tmp_path / "pair.csv"
    with LogWriter(path, 2, {"settings": {"min_pulse": [0.004, 0.006], "pwm_hz": 50.0}}, exhaust=True) as w:
        w.write(_frames(5))
    header = path.read_text().splitlines()[0].split(",")
    assert "ch1_exhaust_duty" in header and "ch2_exhaust_duty" in header and header == columns(2, exhaust=True)
    log = read_log(path)
    assert FORMAT_VERSION == 2 and log.format_version == 2 and log.meta["duty_logged"] == "commanded"
    assert log.exhaust_duty.shape == (5, 2)
    assert log.exhaust_duty[3, 0] == pytest.approx(0.25) and log.exhaust_duty[3, 1] == 0.0
    assert log.setting("min_pulse", 2) == 0.006 and log.setting("pwm_hz", 2) == 50.0
    assert log.setting("filter_tau", 1, default=0.1) == 0.1


def test_3_2_log_has_no_exhaust_column_and_blank_exhaust_reads_nan(tmp_path):
    path = tmp_path / "a.csv"
    with LogWriter(path, 2) as w:
        w.write(_frames(3))
    assert "exhaust" not in path.read_text().splitlines()[0] and read_log(path).exhaust_duty is None
    user = tmp_path / "user.csv"
    user.write_text("time_s,ch1_pressure_Pa,ch1_duty,ch1_exhaust_duty,ch2_pressure_Pa,ch2_duty\n"
                    "0,0,0.5,,0,0\n0.01,100,0,0.3,0,0\n")
    log = read_log(user)
    assert np.isnan(log.exhaust_duty[0, 0]) and log.exhaust_duty[1, 0] == pytest.approx(0.3)
    assert np.isnan(log.exhaust_duty[:, 1]).all()


def test_latched_duty_and_bad_sidecars(tmp_path):
    path = tmp_path / "l.csv"
    with LogWriter(path, 2, duty_logged="latched") as w:
        w.write(_frames(2))
    assert read_log(path).duty_logged == "latched"
    with pytest.raises(SoftgripError, match="duty_logged"):
        LogWriter(tmp_path / "x.csv", 1, duty_logged="averaged")
    side = tmp_path / "l.csv.json"
    meta = json.loads(side.read_text())
    side.write_text(json.dumps({**meta, "duty_logged": "sampled"}))
    with pytest.raises(SoftgripError, match="duty_logged must be one of"):
        read_log(path)
    side.write_text(json.dumps({**meta, "format_version": 3}))
    with pytest.raises(SoftgripError, match="format_version 3"):
        read_log(path)


def test_channel_setting_scalar_and_list():
    s = {"kp": [1.0, 2.0], "pwm_hz": 20.0}
    assert channel_setting(s, "kp", 2) == 2.0 and channel_setting(s, "pwm_hz", 4) == 20.0
    with pytest.raises(SoftgripError, match="no value for channel 3"):
        channel_setting(s, "kp", 3)
