"""Firmware budgets and link figures: flash and static RAM of the AVR build against 32 KB / 2 KB, frame-parser
fuzz throughput over >= 10^6 random and mutated frames (and that no unverified frame was acted on), and the
telemetry frame size on the wire at 4 channels with the resulting maximum frame rate at 250000 Bd, and the
tick cycles of the AVR build in simavr (GPIOR0 marker) in four scenarios: 4 channels in PID tracking a setpoint
and 4 channels playing 64-point trajectories, each with the default settings and with the heaviest paths, all
with telemetry at 500 Hz; and the stack's high-water mark over those runs (painted RAM read in simavr:
firmware/tools/stack_watch.c) with the margin it leaves. The lossless telemetry rate comes from the emulator's
bench module."""
from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from . import Figure

ROOT = Path(__file__).resolve().parents[3]
FIRMWARE = ROOT / "firmware"
ELF = ROOT / "build" / "firmware" / "softgrip-mega2560.elf"
FLASH_BUDGET = 32 * 1024
RAM_BUDGET = 2 * 1024
SRAM_BYTES = 8 * 1024           # the ATmega2560's internal SRAM, 0x0200..0x21FF
SRAM_END = 0x21FF
FUZZ_FRAMES = 1_000_000
BAUD = 250_000
TICK_PERIOD = 16_000          # cycles of the 1 kHz tick at 16 MHz
TICK_BUDGET = TICK_PERIOD // 4
STACK_WATCH = ROOT / "build" / "stack-watch"
STACK_WATCH_SRC = FIRMWARE / "tools" / "stack_watch.c"
HARNESS_DIR = ROOT / "host" / "softgrip" / "emulator" / "harness"


def native_sources() -> list[Path]:
    """Sources of the native test program: the portable core plus firmware/test."""
    return sorted((FIRMWARE / "src" / "core").glob("*.cpp")) + sorted((FIRMWARE / "test").glob("*.cpp"))


def compile_native(out: Path, sanitize: bool, channels: int = 4) -> Path:
    """Compiles the core and its test program with the host g++ (in parallel, rebuilt when a source is newer); returns
    the binary's path.
    """
    gxx = shutil.which("g++")
    if not gxx:
        raise RuntimeError("g++ not found: install the Debian package g++")
    flags = ["-std=c++11", "-Wall", "-Wextra", "-Werror", f"-DSG_CHANNELS={channels}",
             f"-I{FIRMWARE / 'src'}", f"-I{FIRMWARE / 'src' / 'core'}", f"-I{FIRMWARE / 'test'}"]
    flags += ["-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all"] if sanitize else ["-O2"]
    sources = native_sources()
    headers = list((FIRMWARE / "src").rglob("*.h")) + list((FIRMWARE / "test").glob("*.h"))
    newest = max(p.stat().st_mtime for p in sources + headers)
    stamp = out.with_suffix(".flags")
    if out.exists() and out.stat().st_mtime >= newest and stamp.exists() and stamp.read_text() == " ".join(flags):
        return out
    objdir = out.parent / (out.name + ".obj")
    objdir.mkdir(parents=True, exist_ok=True)

    def compile_one(src: Path) -> Path:
        obj = objdir / (src.parent.name + "_" + src.stem + ".o")
        r = subprocess.run([gxx, *flags, "-c", str(src), "-o", str(obj)], capture_output=True, text=True)
        if r.returncode:
            raise RuntimeError(f"g++ failed on {src.name}:\n{r.stderr}")
        return obj

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        objs = list(pool.map(compile_one, sources))
    link = flags + (["-fsanitize=address,undefined"] if sanitize else [])
    r = subprocess.run([gxx, *link, *map(str, objs), "-o", str(out)], capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(f"link failed:\n{r.stderr}")
    stamp.write_text(" ".join(flags))
    return out


def build_firmware(extra: list[str] | None = None) -> Path:
    """Runs `make firmware` (Debian avr-gcc) and returns the ELF."""
    r = subprocess.run(["make", "-s", "-j2", "firmware", *(extra or [])], cwd=ROOT, capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(f"make firmware failed:\n{r.stdout}\n{r.stderr}")
    return ELF


def avr_sizes(elf: Path) -> dict[str, int]:
    """Section sizes (bytes) of an AVR ELF: flash = .text + .data, static RAM = .data + .bss + .noinit."""
    out = subprocess.run(["avr-size", "-A", str(elf)], capture_output=True, text=True, check=True).stdout
    sec = {m.group(1): int(m.group(2)) for m in re.finditer(r"^\.(\w+)\s+(\d+)", out, re.M)}
    text, data, bss, noinit = (sec.get(k, 0) for k in ("text", "data", "bss", "noinit"))
    return {"text": text, "data": data, "bss": bss, "noinit": noinit, "flash": text + data,
            "ram": data + bss + noinit}


def fuzz(binary: Path, frames: int, seed: int = 1) -> dict:
    """Runs the native fuzz (parser level + a share through the whole core) and returns its JSON counts."""
    r = subprocess.run([str(binary), "fuzz", str(frames), str(seed)], capture_output=True, text=True, timeout=600)
    result = json.loads(r.stdout.strip().splitlines()[-1])
    result["returncode"] = r.returncode
    return result


def case_notes(binary: Path, case: str) -> dict[str, float]:
    """Notes ("key=value") printed by one native test case."""
    r = subprocess.run([str(binary), "run", case], capture_output=True, text=True, timeout=120)
    return {k: float(v) for k, v in re.findall(r"(\w+)=([-+0-9.eE]+)", r.stdout)}


def build_stack_watch() -> Path:
    """Builds firmware/tools/stack_watch.c (the simavr harness that reads the stack's high-water mark) when stale."""
    srcs = [STACK_WATCH_SRC, HARNESS_DIR / "avr_harness.c", HARNESS_DIR / "lockstep.h"]
    if STACK_WATCH.exists() and STACK_WATCH.stat().st_mtime >= max(p.stat().st_mtime for p in srcs):
        return STACK_WATCH
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "simavr"], capture_output=True, text=True).stdout.split()
    STACK_WATCH.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run([shutil.which("cc") or "gcc", "-O2", "-std=gnu11", "-o", str(STACK_WATCH), str(STACK_WATCH_SRC),
                    f"-I{HARNESS_DIR}", *(flags or ["-I/usr/include/simavr", "-lsimavr"])], check=True)
    return STACK_WATCH


def data_symbol(elf: Path, name: str) -> int:
    """Address of an ELF symbol in the AVR data space (avr-nm gives it with the 0x800000 data offset)."""
    out = subprocess.run(["avr-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[2] == name:
            return int(parts[0], 16) & 0xFFFF
    raise RuntimeError(f"{name} not in {elf}")


# Mean and worst control-tick cycles over `seconds` of emulated time (simavr's GPIOR0 instrument). With dev, the
# host queries STATUS back to back meanwhile (a command stream: received bytes land in the ticks).
def _tick_window(emu, seconds: float, dev=None) -> tuple[float, int]:
    s0 = emu.stats()
    if dev is None:
        emu.wait_emulated(seconds)
    else:
        end = emu.emulated_time + seconds
        while emu.emulated_time < end:
            dev.status()
    s1 = emu.stats()
    ticks = s1.ticks - s0.ticks
    mean = (s1.tick_mean_cycles * s1.ticks - s0.tick_mean_cycles * s0.ticks) / ticks
    return mean, s1.tick_max_cycles


# Heaviest per-channel path the firmware has, for the "all paths" scenarios: the hold rig (2/2 valve pairs: both
# coil drivers per channel and the bidirectional output; supply sensor on A4: pump hysteresis), every PID term
# non-zero (kp, ki, kd, kff), the setpoint rate limit on, hit-and-hold on (hold duty chopped every tick); the
# host streams STATUS queries through both windows.
HEAVY_SETTINGS = {"kd": 2.0e-8, "kff": 1.0e-6, "rate_limit": 5.0e3, "hit_time": 0.005, "hold_duty": 0.5}


@contextlib.contextmanager
def stack_watch(elf: Path, out: Path):
    """Runs the avr backend's boards in the stack_watch harness while the block runs: each writes the lowest address the
    stack of image elf reached to out when it shuts down.
    """
    from ..emulator import backends
    saved = backends.AVR_HARNESS, {k: os.environ.get(k) for k in ("SG_STACK_FROM", "SG_STACK_OUT")}
    backends.AVR_HARNESS = build_stack_watch()
    os.environ["SG_STACK_FROM"] = f"{data_symbol(elf, '__heap_start'):x}"
    os.environ["SG_STACK_OUT"] = str(out)
    try:
        yield
    finally:
        backends.AVR_HARNESS = saved[0]
        for key, value in saved[1].items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def tick_cycles(seconds: float = 3.0, heavy: bool = False, firmware: Path | None = None) -> dict[str, tuple[float, int]]:
    """Tick cycles (CPU cycles) of the AVR build with the plant over windows of `seconds` s: PID on 4 channels, then
    trajectories on 4 channels, telemetry 500 Hz. heavy: the hold rig with HEAVY_SETTINGS (the PID ramps at
    rate_limit through the whole first window).
    """
    import numpy as np

    from ..client import Device
    from ..emulator import Emulator, rigs
    from ..settings_file import apply_settings
    out = {}
    plant_config = rigs.plant_config("hold-pair") if heavy else None
    with Emulator(backend="avr", speed="max", step_us=1000.0, plant_config=plant_config, firmware=firmware) as emu:
        with Device.open(emu.port, timeout=30) as dev:
            dev.clear_faults()
            if heavy:
                apply_settings(dev, {**rigs.settings("hold-pair"), **HEAVY_SETTINGS})
            dev.set_pressure("all", 30e3)
            dev.set_telemetry_rate(500)
            emu.wait_emulated(1.0)
            stream = dev if heavy else None
            out["pid"] = _tick_window(emu, seconds, stream)  # worst: since boot (the instrument keeps one maximum)
            t = np.linspace(0.0, 1.0, 64)
            for ch in range(1, 5):
                dev.load_trajectory(ch, t, 20e3 + 15e3 * np.sin(2 * np.pi * t))
            dev.start_trajectory([1, 2, 3, 4], loops=0)
            emu.wait_emulated(0.5)
            out["trajectory"] = _tick_window(emu, seconds, stream)
            out["status_tick_max"] = (float(dev.status().tick_max), 0)
    return out


def read_stack_low(path: Path) -> int:
    """Lowest stack address written to path by stack_watch (the file's "low" line)."""
    fields = dict(line.split() for line in path.read_text().splitlines() if line.strip())
    return int(fields["low"], 16)


def run() -> list[Figure]:
    """Figures of the firmware: flash and static RAM (bytes), the frame-parser fuzz, the telemetry frame (bytes) and
    rate (frames/s) on the link, tick cost (CPU cycles) per scenario and the stack's margin, against their budgets.
    """
    figs = []
    sizes = avr_sizes(build_firmware())
    figs.append(Figure("firmware flash (text + data)", sizes["flash"], "B", f"<= {FLASH_BUDGET}",
                       sizes["flash"] <= FLASH_BUDGET, note=f"ATmega2560 has 256 KB; {sizes['text']} text"))
    figs.append(Figure("firmware static RAM (data + bss)", sizes["ram"], "B", f"<= {RAM_BUDGET}",
                       sizes["ram"] <= RAM_BUDGET,
                       note=f"data {sizes['data']}, bss {sizes['bss']}, noinit {sizes['noinit']}; 8 KB on chip"))
    binary = compile_native(ROOT / "build" / "firmware" / "native" / "core_bench", sanitize=False)
    f = fuzz(binary, FUZZ_FRAMES)
    figs.append(Figure("frame parser fuzz throughput", round(f["frames_per_s"]), "frames/s",
                       baseline=f"{f['frames']} frames ({f['bytes']} B): {f['intact']} intact, {f['mutated']} "
                                f"mutated, {f['garbage']} garbage, {f['overlong']} overlong",
                       note="host g++ -O2, one core"))
    figs.append(Figure("unverified frames acted on (fuzz)", f["unverified_acted"], "frames", "== 0",
                       f["unverified_acted"] == 0 and f["returncode"] == 0,
                       note=f"intact rejected {f['intact_rejected']}, CRC-16 collisions {f['crc_collisions']}, "
                            f"whole-core share {f['app_frames']} frames, {f['app_acks']} ACKs for "
                            f"{f['app_verified']} verified"))
    notes = case_notes(binary, "telemetry_wire_size")
    wire = notes["wire_B"]
    rate = BAUD / 10 / wire
    figs.append(Figure("telemetry frame on the wire, 4 channels", wire, "B",
                       note=f"payload {notes['payload_B']:.0f} B + seq, id, CRC, COBS byte, delimiter"))
    figs.append(Figure("max telemetry rate at 250000 Bd (8N1)", round(rate, 1), "frames/s", ">= 500", rate >= 500,
                       note="line-rate bound; the emulator bench measures the lossless rate"))
    from ..emulator.backends import simavr_available
    if simavr_available():
        heavy_label = "heaviest paths"  # HEAVY_SETTINGS on the hold rig
        elf = ELF
        lows = []
        for heavy in (False, True):
            with tempfile.TemporaryDirectory() as tmp:
                mark = Path(tmp) / "stack"
                with stack_watch(elf, mark):
                    tc = tick_cycles(heavy=heavy, firmware=elf)
                lows.append(read_stack_low(mark))
            if heavy:
                heavy_ticks = tc
            extra = f", {heavy_label}" if heavy else ""
            for key, label in (("pid", "4 ch PID tracking 30 kPa"), ("trajectory", "4 ch 64-point trajectories")):
                label = f"{label}{extra} + telemetry 500 Hz"
                mean, worst = tc[key]
                figs.append(Figure(f"control tick mean, {label}", round(mean), "cycles", f"<= {TICK_BUDGET}",
                                   mean <= TICK_BUDGET, note=f"{100 * mean / TICK_PERIOD:.1f} % of the 16000-cycle "
                                   "tick; simavr GPIOR0 marker: every sensor, safety and every coil each tick, one "
                                   "channel's control update a tick (250 Hz each)"))
                how = ("; kp ki kd kff + rate limit, 2/2 pairs, hit-and-hold, supply sensor, STATUS queries back to "
                       "back" if heavy else "")
                figs.append(Figure(f"control tick worst, {label}", worst, "cycles", f"<= {TICK_BUDGET}",
                                   worst <= TICK_BUDGET, note=f"{100 * worst / TICK_PERIOD:.1f} % of the tick{how}"))
            figs.append(Figure(f"STATUS tick_max after both states{extra}", int(tc["status_tick_max"][0]), "cycles",
                               f"<= {TICK_BUDGET}", tc["status_tick_max"][0] <= TICK_BUDGET,
                               note="the firmware's own TCNT1 measurement (includes boot and set-up ticks)"))
        # Baseline in the same run: the same firmware with every channel's control law every tick (1 kHz).
        base_dir = ROOT / "build" / "control-1khz"
        build_firmware(["SG_CONTROL_TICKS=1", f"BUILD={base_dir}"])
        base = tick_cycles(heavy=True, firmware=base_dir / "firmware" / ELF.name)
        for key, label in (("pid", "4 ch PID"), ("trajectory", "4 ch trajectories")):
            b_mean, b_worst = base[key]
            mean, worst = heavy_ticks[key]
            figs.append(Figure(f"control tick worst, {label}, heaviest paths: 250 Hz control / 1 kHz control",
                               round(worst / b_worst, 3), "x", baseline=f"1 kHz: mean {b_mean:.0f}, worst {b_worst}",
                               note=f"250 Hz: mean {mean:.0f}, worst {worst}; baseline built with "
                                    "SG_CONTROL_TICKS=1 (every channel's control every tick)"))
        heap, ramend = data_symbol(elf, "__heap_start"), SRAM_END
        stack = ramend + 1 - min(lows)
        margin = min(lows) - heap
        figs.append(Figure("stack high-water mark (simavr, painted RAM), all four scenarios", stack, "B",
                           note=f"static RAM {sizes['ram']} B + stack {stack} B = {sizes['ram'] + stack} B"))
        figs.append(Figure("stack margin: RAM never reached between the static data and the stack", margin, "B",
                           "> 0", margin > 0, note=f"of the ATmega2560's {SRAM_BYTES} B; the stack grows down from "
                           f"0x{ramend:04X} to 0x{min(lows):04X}, the static data end at 0x{heap:04X}"))
    return figs
