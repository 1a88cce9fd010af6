"""Where the control tick's cycles go: runs the firmware bench's two scenarios (softgrip.bench.firmware: 4 ch PID
tracking 30 kPa + telemetry 500 Hz, then 4 ch 64-point trajectories + telemetry 500 Hz) in tick_profile.c (the
simavr harness with a PC histogram of the GPIOR0 window) and prints cycles per tick by function, for the mean
tick and for the worst tick of each scenario. Not part of the test run.

    .venv/bin/python firmware/tools/tick_profile.py [--heavy] [--lines N] [--seconds S]

SG_PROFILE_KEEP=DIR keeps the raw dumps (DIR/dump.1: PID, DIR/dump.3: trajectories).
--heavy runs the bench's heaviest configuration instead (HEAVY_SETTINGS on the hold rig).
--from-start: the trajectory figures include loading and starting the profiles (the bench's worst does).
--lines N also prints the N busiest source lines (avr-addr2line -i: inlined code shows where it was written).
"""
from __future__ import annotations

import argparse
import bisect
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host"))
ELF = ROOT / "build" / "firmware" / "softgrip-mega2560.elf"
BIN = ROOT / "build" / "tick-profile"
SRC = Path(__file__).with_name("tick_profile.c")


# Builds the profiling harness when it is missing or older than its sources.
def build() -> None:
    harness = ROOT / "host" / "softgrip" / "emulator" / "harness"
    srcs = [SRC, harness / "avr_harness.c", harness / "lockstep.h"]
    if BIN.exists() and BIN.stat().st_mtime >= max(p.stat().st_mtime for p in srcs):
        return
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "simavr"], capture_output=True, text=True).stdout.split()
    flags = flags or ["-I/usr/include/simavr", "-lsimavr"]
    BIN.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run([shutil.which("cc") or "gcc", "-O2", "-std=gnu11", "-o", str(BIN), str(SRC), f"-I{harness}", *flags],
                   check=True)


# Function address ranges of the ELF: sorted starts, names, ends.
def symbols() -> tuple[list[int], list[str], list[int]]:
    out = subprocess.run(["avr-nm", "-n", "-C", "-S", str(ELF)], capture_output=True, text=True, check=True).stdout
    rows = []
    for line in out.splitlines():
        parts = line.split(maxsplit=3)
        if len(parts) == 4 and parts[2].lower() == "t":
            rows.append((int(parts[0], 16), parts[3], int(parts[0], 16) + int(parts[1], 16)))
    rows.sort()
    return [r[0] for r in rows], [r[1] for r in rows], [r[2] for r in rows]


# Name of the function holding address a.
def owner(syms, a: int) -> str:
    starts, names, ends = syms
    i = bisect.bisect_right(starts, a) - 1
    return names[i] if i >= 0 and a < ends[i] else f"?{a:x}"


# Parses one dump: ticks, histogram {addr: cycles}, worst total, worst tick's {addr: cycles}.
def read_dump(path: Path):
    hist, worst = Counter(), Counter()
    ticks = worst_total = 0
    for line in path.read_text().splitlines():
        k, *v = line.split()
        if k == "ticks":
            ticks = int(v[0])
        elif k == "worst":
            worst_total = int(v[0])
        elif k == "h":
            hist[int(v[0], 16)] += int(v[1])
        elif k == "w":
            worst[int(v[0], 16)] += int(v[1])
    return ticks, hist, worst_total, worst


# Prints cycles per tick by function (and optionally the busiest source lines).
def report(title: str, hist: Counter, per: float, syms, lines: int) -> None:
    by_fn = Counter()
    for a, c in hist.items():
        by_fn[owner(syms, a)] += c
    total = sum(by_fn.values()) / per
    print(f"\n{title}: {total:.0f} cycles per tick")
    for name, c in by_fn.most_common():
        if c / per >= 5:
            print(f"  {c / per:8.0f}  {name}")
    if lines:
        top = list(hist.items())
        addrs = [f"{a:x}" for a, _ in top]
        out = subprocess.run(["avr-addr2line", "-e", str(ELF), *addrs], capture_output=True, text=True).stdout.split("\n")
        by_line = Counter()
        for (a, c), where in zip(top, out):
            by_line[where.replace(str(ROOT) + "/", "")] += c
        for where, c in by_line.most_common(lines):
            print(f"    {c / per:8.1f}  {where}")


# Signals the harness to dump and waits for the file.
def take(pid: int, base: Path, n: int) -> Path:
    path = Path(f"{base}.{n}")
    os.kill(pid, signal.SIGUSR1)
    deadline = time.monotonic() + 30
    while not path.exists():
        if time.monotonic() > deadline:
            raise RuntimeError("the profiling harness wrote no dump")
        time.sleep(0.01)
    return path


# Profiles both scenarios and prints the report.
def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lines", type=int, default=0)
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--from-start", action="store_true",
                    help="the trajectory profile includes loading and starting the profiles (as the bench's worst)")
    ap.add_argument("--heavy", action="store_true", help="the bench's heaviest configuration (hold rig, HEAVY_SETTINGS)")
    args = ap.parse_args()
    subprocess.run(["make", "-s", "-C", str(ROOT), "firmware"], check=True, capture_output=True)
    build()
    import numpy as np

    from softgrip.client import Device
    from softgrip.bench.firmware import HEAVY_SETTINGS
    from softgrip.emulator import Emulator, backends, rigs
    from softgrip.settings_file import apply_settings
    backends.AVR_HARNESS = BIN
    base = Path(os.environ.get("SG_PROFILE_KEEP") or tempfile.mkdtemp(prefix="tick-profile-")) / "dump"
    os.environ["SG_PROFILE_OUT"] = str(base)
    syms = symbols()
    dumps = {}
    plant_config = rigs.plant_config("hold-pair") if args.heavy else None
    with Emulator(backend="avr", speed="max", step_us=1000.0, plant_config=plant_config) as emu:
        pid = emu.harness.proc.pid
        with Device.open(emu.port, timeout=30) as dev:
            dev.clear_faults()
            if args.heavy:
                apply_settings(dev, {**rigs.settings("hold-pair"), **HEAVY_SETTINGS})
            dev.set_pressure("all", 30e3)
            dev.set_telemetry_rate(500)
            emu.wait_emulated(1.0)
            take(pid, base, 0)
            emu.wait_emulated(args.seconds)
            dumps["PID 4 ch + telemetry 500 Hz"] = take(pid, base, 1)
            t = np.linspace(0.0, 1.0, 64)
            for ch in range(1, 5):
                dev.load_trajectory(ch, t, 20e3 + 15e3 * np.sin(2 * np.pi * t))
            dev.start_trajectory([1, 2, 3, 4], loops=0)
            emu.wait_emulated(0.5)
            if not args.from_start:
                take(pid, base, 2)
            emu.wait_emulated(args.seconds)
            dumps["trajectories 4 ch + telemetry 500 Hz"] = take(pid, base, 2 if args.from_start else 3)
    for title, path in dumps.items():
        ticks, hist, worst_total, worst = read_dump(path)
        report(f"{title}, mean over {ticks} ticks", hist, ticks, syms, args.lines)
        report(f"{title}, worst tick ({worst_total} cycles)", worst, 1, syms, args.lines)


if __name__ == "__main__":
    main()
