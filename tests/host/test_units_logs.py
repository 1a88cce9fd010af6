"""Unit parsing at the edges and the log writer/reader."""
import numpy as np
import pytest

from softgrip.errors import SoftgripError
from softgrip.logs import LogWriter, columns, read_log
from softgrip.protocol import encode_payload
from softgrip.protocol.telemetry import TelemetryDecoder
from softgrip.units import parse_duration, parse_mass, parse_pressure


@pytest.mark.parametrize("text,pa", [("50kPa", 50e3), ("0.5 MPa", 5e5), ("2bar", 2e5), ("1psi", 6894.757293168),
                                     ("120", 120e3), ("300Pa", 300.0), ("1e2 kPa", 1e5), (".5MPa", 5e5)])
def test_pressure_units(text, pa):
    assert parse_pressure(text) == pytest.approx(pa)


@pytest.mark.parametrize("text", ["", "kPa", "5 kpaa", "five kPa", "5 k Pa"])
def test_pressure_errors(text):
    with pytest.raises(SoftgripError):
        parse_pressure(text)


def test_other_units():
    assert parse_duration("250ms") == pytest.approx(0.25)
    assert parse_mass("300g") == pytest.approx(0.3)
    with pytest.raises(SoftgripError, match="needs a unit"):
        parse_pressure("5", default_unit=None)


def _frames(n, skip=()):
    dec = TelemetryDecoder()
    out = []
    for c in range(n):
        if c in skip:
            continue
        p = encode_payload("TELEMETRY", counter=c, time=c * 0.005, flags=1, faults=0, supply=0, rx_errors=0,
                           pressure=[c * 32.0, 1000.0], setpoint=[5e4, 0], duty=[0.25, 0], mode_fault=[3 << 5, 0])
        out.append(dec.decode(p))
    return out


def test_log_roundtrip_with_gaps_and_angles(tmp_path):
    path = tmp_path / "a.csv"
    with LogWriter(path, 2, {"rig": "test"}, angles=True) as w:
        w.write(_frames(10, skip={4, 5}), angles_deg=[[10.0, 20.0]] * 8)
    log = read_log(path)
    assert len(log) == 8 and log.channels == 2
    assert log.frames_lost == 2 and log.gap[4] == 2
    assert log.pressure[3, 0] == pytest.approx(96.0)
    assert log.duty[0, 0] == pytest.approx(0.25) and log.mode[0, 0] == 3
    assert log.angle[0, 1] == pytest.approx(np.deg2rad(20.0))
    assert log.meta["rig"] == "test" and log.meta["gaps"] == 2 and "finished" in log.meta


def test_minimal_user_log_reads(tmp_path):
    path = tmp_path / "user.csv"
    path.write_text("time_s,ch1_pressure_Pa,ch1_duty\n0,0,0.5\n0.01,100,0.5\n")
    log = read_log(path)
    assert log.channels == 1 and np.isnan(log.setpoint).all() and log.duty[1, 0] == 0.5


def test_malformed_logs_are_one_line_errors(tmp_path):
    bad = tmp_path / "b.csv"
    bad.write_text("time_s,ch1_pressure_Pa\n0,1\n0.1,abc,3\n")
    with pytest.raises(SoftgripError):
        read_log(bad)
    with pytest.raises(SoftgripError, match="cannot read"):
        read_log(tmp_path / "missing.csv")


def test_columns_are_unit_bearing():
    cols = columns(4)
    assert cols[:3] == ["time_s", "counter", "ch1_pressure_Pa"] and cols[-1] == "gap"
    assert len(cols) == 2 + 4 * 5 + 4 + 1


def test_writer_unwraps_the_firmware_clock(tmp_path):
    dec = TelemetryDecoder()
    frames = []
    for c, t in enumerate([4294.0, 4294.9, 0.1, 1.0]):
        p = encode_payload("TELEMETRY", counter=c, time=t, flags=0, faults=0, supply=0, rx_errors=0,
                           pressure=[0.0], setpoint=[0.0], duty=[0.0], mode_fault=[0])
        frames.append(dec.decode(p))
    path = tmp_path / "wrap.csv"
    with LogWriter(path, 1) as w:
        w.write(frames)
    log = read_log(path)
    assert np.all(np.diff(log.time) > 0)
    assert log.time[2] == pytest.approx(4294.967296 + 0.1)
