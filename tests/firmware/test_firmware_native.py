"""Native unit tests of the firmware core: compiled with the host g++ (ASan + UBSan) from firmware/src/core and
firmware/test, run case by case, checked here. Cross-checks CRC and COBS against independent Python code."""
from __future__ import annotations

import binascii
import json
import random
import subprocess

import pytest

from tooling import require_tool
from softgrip.bench.firmware import compile_native, fuzz

GROUPS = {
    "cobs": ["cobs_vectors", "cobs_roundtrip_and_malformed"],
    "crc": ["crc_vectors", "crc_update_equals_the_bitwise_definition"],
    "parser": ["parser_good_frame", "parser_bad_crc", "parser_cobs_error", "parser_bad_length",
               "parser_overflow_resync", "dispatch_unknown_and_bad_length"],
    "modes": ["mode_vent", "mode_duty_step_and_pwm", "mode_pot_duty", "mode_bangbang",
              "mode_bangbang_exhaust_holds", "mode_pid_step", "mode_pid_exhaust_valve", "pid_rate_limit",
              "pid_feed_forward_and_derivative", "pid_fixed_point_saturates"],
    "anti_windup": ["pid_anti_windup"],
    "trajectory": ["trajectory_timing_and_loops", "trajectory_boundary_prepared_outside_tick", "trajectory_rules", "recip_matches_division"],
    "retransmit": ["retransmitted_start_is_not_run_twice", "retransmitted_save_is_acked_once_and_not_saved_again",
                   "retransmitted_refusal_and_queries"],
    "valve_pump": ["valve_min_pulse", "valve_periods_staggered_across_channels", "valve_fast_on_ticks_matches_division", "valve_hit_and_hold", "pump_on_demand_idle_timeout", "pump_supply_hysteresis"],
    "safety": ["boot_safe_and_identify", "link_watchdog", "overpressure_trip", "estop_input_latches",
               "estop_command_latches", "sensor_fault_vents_channel", "setpoint_clip"],
    "refusal": ["latched_refusal_changes_nothing", "out_of_range_refusal_changes_nothing"],
    "settings": ["settings_layout_matches_schema", "settings_defaults_on_blank_eeprom", "settings_save_load_crc",
                 "settings_corruption_defaults", "settings_two_slots_newest_valid_wins",
                 "settings_busy_while_saving_and_reset"],
    "telemetry": ["telemetry_rate_and_content", "telemetry_wire_size", "telemetry_never_blocks",
                  "telemetry_lossless_500hz"],
}


@pytest.fixture(scope="module")
def core_tests(tmp_path_factory):
    require_tool("g++", "g++")
    return compile_native(tmp_path_factory.mktemp("fw") / "core_tests", sanitize=True)


def _run(binary, *args, timeout=120):
    return subprocess.run([str(binary), *args], capture_output=True, text=True, timeout=timeout)


def test_every_case_is_in_a_group(core_tests):
    listed = set(_run(core_tests, "list").stdout.split())
    grouped = {c for cases in GROUPS.values() for c in cases}
    assert listed == grouped


@pytest.mark.parametrize("group", sorted(GROUPS))
def test_group(core_tests, group):
    r = _run(core_tests, "run", *GROUPS[group])
    lines = r.stdout.splitlines()
    passed = [ln.split()[1] for ln in lines if ln.startswith("PASS")]
    assert r.returncode == 0 and passed == GROUPS[group], r.stdout + r.stderr


def test_crc_matches_binascii(core_tests):
    rng = random.Random(7)
    blobs = [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 70))) for _ in range(200)]
    r = _run(core_tests, "crc", *(b.hex() for b in blobs))
    got = [int(x, 16) for x in r.stdout.split()]
    assert got == [binascii.crc_hqx(b, 0xFFFF) for b in blobs]


def _cobs_reference(data: bytes) -> bytes:
    out, block = bytearray(), bytearray()
    for b in data:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block.clear()
        else:
            block.append(b)
            if len(block) == 254:
                out += b"\xff" + block
                block.clear()
    return bytes(out + bytes([len(block) + 1]) + block)


def test_cobs_matches_python_reference(core_tests):
    rng = random.Random(11)
    blobs = [b""] + [bytes(rng.choice([0, rng.randrange(256)]) for _ in range(rng.randrange(1, 250)))
                     for _ in range(200)]
    r = _run(core_tests, "cobs", *(b.hex() or "-" for b in blobs))
    assert r.stdout.split() == [_cobs_reference(b).hex() for b in blobs]


def test_parser_fuzz_bounded(core_tests):
    f = fuzz(core_tests, 40_000, seed=20261213)
    assert f["returncode"] == 0, f
    assert f["unverified_acted"] == 0
    assert f["intact_rejected"] == 0
    assert f["intact"] > 10_000 and f["mutated"] > 10_000 and f["overlong"] > 500
    assert f["crc_collisions"] <= 3  # CRC-16: about 1 in 65536 damaged frames may pass
    assert f["app_ok"] and f["app_rx_frames"] == f["app_verified"] == f["app_acks"]


def test_core_builds_with_8_channels(tmp_path):
    require_tool("g++", "g++")
    binary = compile_native(tmp_path / "core_tests8", sanitize=False, channels=8)
    r = _run(binary, "run", "boot_safe_and_identify", "mode_pid_step", "sensor_fault_vents_channel",
             "settings_layout_matches_schema", "telemetry_wire_size")
    assert r.returncode == 0, r.stdout + r.stderr
