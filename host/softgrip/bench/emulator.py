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


# CPU seconds a process has used (user + system), from /proc.
def _cpu_seconds(pid: int) -> float:
    import os
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


# Tick cost, load, speed and telemetry of one backend under load: four channels in PID, telemetry at 500/s.
# "speed" is emulated s per wall s; "one_core" is emulated s per CPU s of the whole emulation (this process:
# lockstep driver, plant and client; plus the harness process), the speed it would reach alone on one core;
# "emulation_core" leaves the client out: the driver thread (lockstep, plant, pty) and the harness.
def _loaded_run(backend: str, seconds: float, step_us: float) -> dict:
    from ..client import Device
    from ..emulator import Emulator
    with Emulator(backend=backend, speed="max", step_us=step_us) as emu:
        with Device.open(emu.port, timeout=30) as dev:
            dev.clear_faults()
            dev.set_pressure("all", 30e3)
            pid = emu.harness.proc.pid
            s0, w0, c0, h0 = emu.stats(), time.monotonic(), time.process_time(), _cpu_seconds(pid)
            d0 = emu.call(time.thread_time)
            rate, lost = _telemetry(emu, dev, seconds)
            d1 = emu.call(time.thread_time)
            s1, w1, c1, h1 = emu.stats(), time.monotonic(), time.process_time(), _cpu_seconds(pid)
            tx_dropped = dev.status().counters["tx_dropped"]
    ticks = s1.ticks - s0.ticks
    mean = (s1.tick_mean_cycles * s1.ticks - s0.tick_mean_cycles * s0.ticks) / ticks if ticks else 0.0
    emulated = s1.emulated_s - s0.emulated_s
    return {"speed": emulated / (w1 - w0), "one_core": emulated / ((c1 - c0) + (h1 - h0)),
            "emulation_core": emulated / ((d1 - d0) + (h1 - h0)), "driver_ms": 1e3 * (d1 - d0) / emulated,
            "harness_ms": 1e3 * (h1 - h0) / emulated, "python_ms": 1e3 * (c1 - c0) / emulated,
            "tick_mean": mean, "tick_max": s1.tick_max_cycles, "rate": rate, "lost": lost + tx_dropped}


# simavr alone on the firmware, no plant, no pty, no host: the speed ceiling of the avr backend, emulated s per
# CPU s of the harness. `loaded`: the same work as the lockstep run (four channels in PID at 30 kPa on steady
# 0.9 V sensor inputs, telemetry at 500/s), the commands written straight into the harness's UART queue.
def _raw_simavr_speed(seconds: float = 2.0, loaded: bool = False) -> float:
    from .. import protocol as P
    from ..emulator.backends import harness_command
    from ..emulator.lockstep import F_CPU, Harness
    h = Harness(harness_command("avr"))
    try:
        h.set_vref(5.0)
        h.set_analogs([(i, 0.9 if loaded else 0.2) for i in range(4)])
        h.advance(F_CPU // 10)
        if loaded:
            frames = [("CLEAR_FAULTS", {}), ("SET_PRESSURE", {"channel": P.CHANNEL_ALL, "pressure": 30000}),
                      ("SET_TELEMETRY", {"rate": 500})]
            for seq, (name, values) in enumerate(frames, 1):
                h.uart_in(P.encode_frame(seq, P.MESSAGES[name].id, P.encode_payload(name, **values)))
            h.advance(F_CPU // 10)
        c0 = _cpu_seconds(h.proc.pid)
        for _ in range(int(seconds * 100)):
            h.advance(F_CPU // 100)
        return seconds / (_cpu_seconds(h.proc.pid) - c0)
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
    """Figures of the emulator: the control tick's cost (CPU cycles) and CPU load (%) in simavr, emulation speed
    (x real time) of the avr and native backends against simavr's own ceiling measured in the same run, and the
    telemetry rate (frames/s) received without loss.
    """
    from ..emulator.backends import simavr_available
    figs: list[Figure] = []
    native = _loaded_run("native", 30.0, 1000.0)
    if simavr_available():
        # the ceiling is measured just before and just after the lockstep run and averaged: on a shared machine
        # simavr's speed per CPU s drifts with the load, and the ratio should compare like with like
        raw_before = _raw_simavr_speed(loaded=True)
        avr = _loaded_run("avr", 5.0, 1000.0)
        raw_after = _raw_simavr_speed(loaded=True)
        raw_idle = _raw_simavr_speed()
        raw = (raw_before + raw_after) / 2
        figs += [
            Figure("control tick, mean (simavr, GPIOR0)", round(avr["tick_mean"]), "cycles", f"<= {TICK_BUDGET}",
                   avr["tick_mean"] <= TICK_BUDGET, note="4 channels PID, telemetry 500/s"),
            Figure("control tick, worst (simavr, GPIOR0)", avr["tick_max"], "cycles", f"<= {TICK_BUDGET}",
                   avr["tick_max"] <= TICK_BUDGET,
                   note=f"{100 * avr['tick_max'] / TICK_PERIOD:.1f} % of the 16000-cycle tick (budget 25 %)"),
            Figure("CPU load in the control tick", round(100 * avr["tick_mean"] / TICK_PERIOD, 1), "%", "<= 25",
                   avr["tick_mean"] <= TICK_BUDGET),
            Figure("raw simavr ceiling, same load", round(raw, 2), "x real time", "reference", None,
                   baseline=f"idle firmware {raw_idle:.2f}x",
                   note=f"harness alone, emulated s per CPU s: 4 channels PID, telemetry 500/s, no plant, no pty; "
                        f"mean of {raw_before:.2f}x before and {raw_after:.2f}x after the avr lockstep run"),
            Figure("emulation speed, avr backend, one core", round(avr["one_core"], 2), "x real time", ">= 3",
                   avr["one_core"] >= 3, baseline=f"raw simavr {raw:.2f}x ({avr['one_core'] / raw:.0%} of it)",
                   note=f"emulated s per CPU s; per emulated s: harness {avr['harness_ms']:.0f} ms, "
                        f"driver + plant + client {avr['python_ms']:.0f} ms (driver thread {avr['driver_ms']:.0f}); "
                        f"wall {avr['speed']:.2f}x (shared machine)"),
            Figure("emulation speed, avr backend, without the client", round(avr["emulation_core"], 2), "x real time",
                   "reference", None, baseline=f"raw simavr {raw:.2f}x ({avr['emulation_core'] / raw:.0%} of it)",
                   note="driver thread (lockstep, plant, pty) + harness, per CPU s; the client decoding 500 frames/s "
                        "is the host's work"),
            Figure("lossless telemetry, avr backend", round(avr["rate"], 1), "frames/s", ">= 500, 0 lost",
                   avr["rate"] >= 499.5 and avr["lost"] == 0, note=f"{avr['lost']} lost in 5 emulated s"),
        ]
    figs += [
        Figure("emulation speed, native backend, one core", round(native["one_core"], 2), "x real time", ">= 50",
               native["one_core"] >= 50,
               note=f"core on the host, 1 ms lockstep steps; per emulated s: harness {native['harness_ms']:.0f} ms, "
                    f"driver + plant + client {native['python_ms']:.0f} ms (driver thread {native['driver_ms']:.0f}); "
                    f"wall {native['speed']:.2f}x"),
        Figure("emulation speed, native backend, without the client", round(native["emulation_core"], 2),
               "x real time", "reference", None,
               note="driver thread (lockstep, plant, pty) + harness, per CPU s"),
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
