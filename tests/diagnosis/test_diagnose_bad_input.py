"""Bad and unusual input to `softgrip diagnose`: a verdict or a one-line error, never a traceback."""
import json
import shutil
import subprocess
import sys

import pytest

from tooling import require_tool

from softgrip.diagnosis import diagnose
from softgrip.diagnosis.synth.cases import draw_case, write_case
from softgrip.errors import SoftgripError

FAST = ["sensor_offset_gain", "sensor_lag"]     # a small library keeps these tests quick


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    require_tool("gcc", "gcc")
    require_tool("g++", "g++")
    base = tmp_path_factory.mktemp("bad")
    none = write_case(draw_case("none", 1), base / "none", fit_seconds=16.0, hold_seconds=10.0)
    offset = write_case(draw_case("sensor_offset_gain", 3), base / "offset", fit_seconds=16.0, hold_seconds=6.0)
    return base, none, offset


# Rewrites a log's CSV through edit(header, rows) -> (header, rows); copies the sidecar unless told otherwise.
def rewrite(src, dst, edit, sidecar=True):
    lines = src.read_text().splitlines()
    header, rows = edit(lines[0].split(","), [ln.split(",") for ln in lines[1:]])
    dst.write_text("\n".join([",".join(header)] + [",".join(r) for r in rows]) + "\n")
    if sidecar:
        shutil.copy(str(src) + ".json", str(dst) + ".json")
    return dst


def blank_rest_second(header, rows):
    ip, idu = header.index("ch1_pressure_Pa"), header.index("ch1_duty")
    n = 0
    for r in rows[400:]:
        if float(r[idu]) == 0.0 and n < 200:        # one second at 200 Hz while the valve is off
            r[ip] = ""
            n += 1
        elif n:
            break
    assert n == 200
    return header, rows


def cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "softgrip", "diagnose", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout)


def test_blank_pressure_second_gives_a_verdict_on_the_cli(logs):
    base, (fit, _), _ = logs
    bad = rewrite(fit, base / "blank.csv", blank_rest_second)
    model = base / "model.toml"
    from softgrip.plant import PlantConfig
    PlantConfig().dump(model)
    r = cli(bad, "--model", model, "--json", "--candidates", ",".join(FAST))
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["verdict"] == "no significant gap"
    assert "Traceback" not in r.stderr


def test_nan_and_gaps_and_unknown_columns(logs):
    base, (fit, hold), _ = logs

    def nan_rows(header, rows):
        ip = header.index("ch1_pressure_Pa")
        for r in rows[1000:1040]:
            r[ip] = "nan"
        return header, rows

    def gap(header, rows):
        return header, rows[:1500] + rows[2100:]       # 3 s of rows lost

    def unknown(header, rows):
        return header + ["lab_temperature_C"], [r + ["21.5"] for r in rows]

    for name, edit in (("nan", nan_rows), ("gap", gap), ("unknown", unknown)):
        d = diagnose([rewrite(fit, base / f"{name}.csv", edit)], holdout=[hold], candidates=FAST, workers=1)
        assert d.verdict == "no significant gap", (name, d.summary)


def test_sidecar_without_settings_or_missing(logs):
    base, (fit, hold), _ = logs
    no_settings = rewrite(fit, base / "nosettings.csv", lambda h, r: (h, r))
    meta = json.loads(no_settings.with_name("nosettings.csv.json").read_text())
    del meta["settings"]
    no_settings.with_name("nosettings.csv.json").write_text(json.dumps(meta))
    no_sidecar = rewrite(fit, base / "nosidecar.csv", lambda h, r: (h, r), sidecar=False)
    for path in (no_settings, no_sidecar):
        d = diagnose([path], holdout=[hold], candidates=FAST, workers=1)
        assert d.verdict in ("no significant gap", "unexplained", "explained", "partly explained"), d.summary


def test_one_channel_log(logs):
    _, (fit, hold), _ = logs
    assert json.loads(open(str(fit) + ".json").read())["channels"] == 1
    d = diagnose([fit], holdout=[hold], candidates=FAST, workers=1)
    assert d.dataset.channels == 1 and d.verdict == "no significant gap", d.summary


def test_holdout_before_the_fitting_log(logs):
    _, (fit, hold), _ = logs
    r = cli("--holdout", hold, fit, "--json", "--quiet", "--candidates", ",".join(FAST))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert [lg["name"] for lg in out["data"]["logs"]] == [fit.name, hold.name]
    assert out["data"]["logs"][1]["fit_rows"] == 0 and out["data"]["logs"][1]["holdout_rows"] > 0


def test_progress_lines_on_stderr(logs):
    _, (fit, hold), _ = logs
    r = cli(fit, "--holdout", hold, "--candidates", FAST[0])
    assert r.returncode == 0, r.stderr
    assert "diagnose: " in r.stderr and "candidate 1/1" in r.stderr


def test_short_holdout_still_decides(logs):
    _, _, (fit, hold) = logs                      # a 6 s held-out log, a sensor offset/gain hidden
    d = diagnose([fit], holdout=[hold], candidates=FAST, workers=1)
    assert d.dataset.hold_seconds < 10.0
    assert d.effects[:1] == ["sensor_offset_gain"], d.summary
    assert len(d.baseline.hold_blocks) >= 8 and d.dataset.block < 2.0


def test_one_line_errors(logs, tmp_path):
    base, (fit, hold), _ = logs
    blank_all = rewrite(fit, tmp_path / "allblank.csv",
                        lambda h, rows: (h, [[("" if h[i] == "ch1_pressure_Pa" else v) for i, v in enumerate(r)]
                                             for r in rows]))
    with pytest.raises(SoftgripError, match="blank"):
        diagnose([blank_all], holdout=[hold])
    bad_setting = rewrite(fit, tmp_path / "badsetting.csv", lambda h, r: (h, r))
    side = tmp_path / "badsetting.csv.json"
    meta = json.loads(side.read_text())
    meta["settings"]["pwm_hz"] = "fast"
    side.write_text(json.dumps(meta))
    short = rewrite(fit, tmp_path / "short.csv", lambda h, r: (h, r[:10]))
    for path, words in ((blank_all, "blank"), (bad_setting, "pwm_hz"), (short, "rows"),
                        (tmp_path / "missing.csv", "cannot read")):
        r = cli(path, "--holdout", hold, "--quiet")
        assert r.returncode != 0 and "Traceback" not in r.stderr, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("softgrip: error:") and words in lines[0], r.stderr
    r = cli("--holdout", hold, "--quiet")
    assert r.returncode != 0 and r.stderr.startswith("softgrip: error:")
