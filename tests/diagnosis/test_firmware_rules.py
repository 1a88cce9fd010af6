"""softgrip.firmware_rules: the firmware core's own valve driver, settings and sensor path on the host, and the
vectorised sensor path the replay uses checked against it."""
import numpy as np
import pytest

from tooling import require_tool

from softgrip.protocol import SETTINGS


@pytest.fixture(scope="module")
def Rules():
    require_tool("g++", "g++")
    from softgrip.firmware_rules import Rules
    return Rules


# On-ticks of one period for duty d (period 50, min pulse 4: the defaults), from the driver's coil states.
def on_ticks(rules, d):
    return int(rules.coils(np.full((rules.period, 1), d), [0]).sum())


def test_defaults_come_from_the_schema(Rules):
    r = Rules({}, 1)
    for name in ("pwm_hz", "min_pulse", "filter_tau", "sensor_zero", "cal_gain"):
        assert r.get(name) == pytest.approx(SETTINGS[name].default, rel=1e-6)
    assert (r.period, r.min_pulse) == (50, 4)


def test_driver_rounds_to_min_pulse_and_multiplies_and_shifts(Rules):
    r = Rules({}, 1)
    assert [on_ticks(r, d) for d in (0.0, 0.02, 0.06, 0.5, 0.95, 0.99, 1.0)] == [0, 0, 4, 25, 46, 50, 50]
    # duty x round(period 65536 / 10000) >> 16: 0.9694 x 50 rounds to 49 (the division gives 48), so the off
    # pulse would be 1 tick and the valve stays open the whole period instead of period - min_pulse
    assert [on_ticks(r, d) for d in (0.9689, 0.9694)] == [46, 50]


def test_phase_and_settings_reach_the_driver(Rules):
    coil = Rules({}, 1).coils(np.full((1000, 1), 0.4), [10])[:, 0]
    assert abs(coil.mean() - 0.4) < 0.01
    assert coil[40] and not coil[60]             # tick 40 starts a period for phase 10
    r = Rules({"pwm_hz": 25.0, "min_pulse": 0.006}, 1)
    assert (r.period, r.min_pulse) == (40, 6)
    assert on_ticks(r, 0.1) == 6                 # 4 ticks rounded up to the minimum pulse


def test_filter_coefficient_is_the_boards_q8(Rules):
    assert Rules({"filter_tau": 0.1}, 1).alpha_q8 == int(256 * 0.001 / 0.101 + 0.5)   # 3/256, not 10/1024
    assert Rules({"filter_tau": 0.0}, 1).alpha_q8 == 256                                # no filtering


def test_vectorised_reading_matches_the_core(Rules):
    rng = np.random.default_rng(3)
    r = Rules({"filter_tau": 0.02, "cal_offset": [0.0, 1500.0], "cal_gain": [1.0, 1.1]}, 2)
    n = 4000
    clean = 41.0 + 300.0 * (np.arange(n) > 500) * (1 - np.exp(-np.arange(n) / 400.0))
    clean = np.stack([clean, clean], axis=1)
    raw = np.floor(clean + rng.normal(0, 0.7, clean.shape) + 0.5)
    core, _ = r.sensors(raw)
    vec = r.reading(raw)
    assert np.max(np.abs(core - vec)) < 30.0     # Pa: the core truncates its filter state to whole Q6 counts
    assert np.mean(core[2000:, 1] - core[2000:, 0]) > 1000.0     # channel 2's calibration applies
    # the mean of the dithered reading is what the replay feeds the filter
    cont = r.reading(clean)
    assert abs(np.mean(cont[1000:, 0] - core[1000:, 0])) < 60.0


def test_refused_setting_is_one_line_error(Rules):
    from softgrip.errors import SoftgripError
    with pytest.raises(SoftgripError, match="pwm_hz"):
        Rules({"pwm_hz": 1e6}, 1)
