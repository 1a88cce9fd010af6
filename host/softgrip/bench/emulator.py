"""Emulator figures: control-tick cycles and CPU load of the real firmware (simavr, GPIOR0 marker), emulation
speed of both backends, the lossless telemetry rate, and the 50 kPa step on the default and the hold rig."""
from __future__ import annotations

import time

from . import Figure

TICK_PERIOD = 16000           # cycles of the 1 kHz tick at 16 MHz
TICK_BUDGET = TICK_PERIOD // 4


# Telemetry over `seconds` of emulated time: (frames/s from the board's own timestamps, frames lost).
def _telemetry(emu, dev, seconds: float) -> tuple[float, int]:
    dev.set_telemetry_rate(500)
    emu.wait_emulated(0.2)
    dev.drain_telemetry()
    gaps0 = dev.gaps
    frames = []
    end = emu.emulated_time + seconds
    while emu.emulated_time < end:
        emu.wait_emulated(min(0.5, end - emu.emulated_time))
        frames += [(t.time, t.counter) for t in dev.drain_telemetry()]
    span = frames[-1][0] - frames[0][0]
    return (len(frames) - 1) / span, dev.gaps - gaps0


# Tick cost, load, speed and telemetry of one backend under load: four channels in PID, telemetry at 500/s.
def _loaded_run(backend: str, seconds: float, step_us: float) -> dict:
    from ..client import Device
    from ..emulator import Emulator
    with Emulator(backend=backend, speed="max", step_us=step_us) as emu:
        with Device.open(emu.port, timeout=30) as dev:
            dev.clear_faults()
            dev.set_pressure("all", 30e3)
            s0, w0 = emu.stats(), time.monotonic()
            rate, lost = _telemetry(emu, dev, seconds)
            s1, w1 = emu.stats(), time.monotonic()
            tx_dropped = dev.status().counters["tx_dropped"]
    ticks = s1.ticks - s0.ticks
    mean = (s1.tick_mean_cycles * s1.ticks - s0.tick_mean_cycles * s0.ticks) / ticks if ticks else 0.0
    return {"speed": (s1.emulated_s - s0.emulated_s) / (w1 - w0), "tick_mean": mean, "tick_max": s1.tick_max_cycles,
            "rate": rate, "lost": lost + tx_dropped}


# simavr alone on the firmware, no plant, no pty, no host: the speed ceiling of the avr backend.
def _raw_simavr_speed(seconds: float = 2.0) -> float:
    from ..emulator.backends import harness_command
    from ..emulator.lockstep import Harness
    h = Harness(harness_command("avr"))
    try:
        h.set_vref(5.0)
        for i in range(4):
            h.set_analog(i, 0.2)
        t0 = time.perf_counter()
        for _ in range(int(seconds * 100)):
            h.advance(160000)
        return seconds / (time.perf_counter() - t0)
    finally:
        h.close()


# 0 -> 50 kPa step on channel 1 of a rig: (rise / open-valve rise, overshoot, steady error Pa).
def _step(rig: str | None) -> tuple[float, float, float]:
    from ..client import Device
    from ..emulator import Emulator, rigs
    from ..settings_file import apply_settings
    from ..emulator.step_response import run_step
    cfg = rigs.plant_config(rig) if rig else None
    with Emulator(backend="native", speed="max", plant_config=cfg) as emu:
        with Device.open(emu.port, timeout=30) as dev:
            if rig:
                apply_settings(dev, rigs.settings(rig))
            dev.clear_faults()
            emu.wait_emulated(1.0)
            r = run_step(emu, dev, 1, 50e3, duration=4.0, steady=1.5)
    return r.rise_ratio, r.metrics.overshoot, r.metrics.steady_error


def run() -> list[Figure]:
    from ..emulator.backends import simavr_available
    figs: list[Figure] = []
    native = _loaded_run("native", 30.0, 5000.0)
    if simavr_available():
        avr = _loaded_run("avr", 5.0, 1000.0)
        raw = _raw_simavr_speed()
        figs += [
            Figure("control tick, mean (simavr, GPIOR0)", round(avr["tick_mean"]), "cycles", f"<= {TICK_BUDGET}",
                   avr["tick_mean"] <= TICK_BUDGET, note="4 channels PID, telemetry 500/s"),
            Figure("control tick, worst (simavr, GPIOR0)", avr["tick_max"], "cycles", f"<= {TICK_BUDGET}",
                   avr["tick_max"] <= TICK_BUDGET,
                   note=f"{100 * avr['tick_max'] / TICK_PERIOD:.1f} % of the 16000-cycle tick (budget 25 %)"),
            Figure("CPU load in the control tick", round(100 * avr["tick_mean"] / TICK_PERIOD, 1), "%", "<= 25",
                   avr["tick_mean"] <= TICK_BUDGET),
            Figure("emulation speed, avr backend", round(avr["speed"], 2), "x real time", ">= 1", avr["speed"] >= 1,
                   baseline=f"simavr alone {raw:.2f}x", note="firmware + plant + pty + client"),
            Figure("lossless telemetry, avr backend", round(avr["rate"], 1), "frames/s", ">= 500, 0 lost",
                   avr["rate"] >= 499.5 and avr["lost"] == 0, note=f"{avr['lost']} lost in 5 emulated s"),
        ]
    figs += [
        Figure("emulation speed, native backend", round(native["speed"], 2), "x real time", ">= 1",
               native["speed"] >= 1, note="core on the host, 5 ms lockstep steps"),
        Figure("lossless telemetry, native backend", round(native["rate"], 1), "frames/s", ">= 500, 0 lost",
               native["rate"] >= 499.5 and native["lost"] == 0, note=f"{native['lost']} lost in 30 emulated s"),
    ]
    # The default rig is shown for reference: it cannot meet the step targets (its 3/2 valves vent the finger in
    # every PWM off-phase), so its rows carry the verdict in the note instead of failing the bench every run.
    for rig, label in ((None, "default rig (3/2)"), ("hold-pair", "hold rig (2/2, 0.6 mm, 100-150 kPa supply)")):
        ratio, overshoot, err = _step(rig)
        checks = [("rise / open-valve rise", round(ratio, 2), "x", "<= 1.3", ratio <= 1.3),
                  ("overshoot", round(100 * overshoot, 1), "%", "<= 5", overshoot <= 0.05),
                  ("mean steady error", round(err), "Pa", "|e| <= 500", abs(err) <= 500)]
        for what, value, unit, target, ok in checks:
            if rig:
                figs.append(Figure(f"50 kPa step {what}, {label}", value, unit, target, ok))
            else:
                figs.append(Figure(f"50 kPa step {what}, {label}", value, unit, "reference", None,
                                   note=f"{'meets' if ok else 'misses'} {target}; the hold rig is the tested one"))
    return figs
