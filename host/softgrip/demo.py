"""The main job on the embedded default: the paper's bending test and a grasp check on the emulated board.

    python -m softgrip.demo [--out build/demo] [--backend avr|native] [--speed max|realtime]

Starts the emulated board (the real firmware in simavr, closed through the simulated fingers), runs the paper's
bending test (0.1-0.5 MPa on four channels) and the grasp test through the same client a real rig uses on the
default rig, then the bending test again on the rig that holds the paper's steps (emulator/rigs/bending-tank),
records the logs and writes the plots; the summary says which rig met which step. Every figure comes from the
emulated board and the simulated plant, never from hardware; the logs' sidecars say so.
"""
from __future__ import annotations

import argparse
import sys
import time
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import SoftgripError
from .units import parse_pressure

RIG = ("emulated board: softgrip firmware in simavr (atmega2560, 16 MHz) on a pty, closed through the simulated "
       "plant softgrip.plant (paper final design, default pneumatics); bending angles are the simulated finger's")
HIGH_RIG = "bending-tank"      # host/softgrip/emulator/rigs/: compressor + 0.1 L tank at 0.60-0.65 MPa, 2/2 pairs
RIG_LABELS = {"default": "default rig (3/2 valves, 3 L/min pump)",
              HIGH_RIG: "tank rig (2/2 pairs, compressor + 0.1 L tank at 0.60-0.65 MPa)"}
SETTLED_PA_S = 10e3           # drift that still counts as settled: above the slope fit's noise at ~20 kPa sd ripple
MODEL_RANGE_DEG = 360.0       # plot limit: one turn (the plant holds the angle at self-contact, below it)


class TraceAngles:
    """The finger's bending angles from the emulator's plant trace (Emulator.start_trace: true pressures and angles
    after every step, batches included), looked up by emulated time.
    """

    def __init__(self, emu):
        self._trace = emu.driver.trace          # appended to by the driver thread, read here
        self._times = np.zeros(0)
        self._angles = np.zeros((0, emu.channels))

    def angles_at(self, t) -> np.ndarray:
        """Bending angles (deg) at emulated times t (s), from the nearest earlier step."""
        new = self._trace[len(self._times):]
        if new:
            self._times = np.concatenate([self._times, [r[0] for r in new]])
            self._angles = np.concatenate([self._angles, [r[2][:self._angles.shape[1]] for r in new]])
        if not len(self._times):
            return np.zeros((len(np.atleast_1d(t)), self._angles.shape[1]))
        k = np.clip(np.searchsorted(self._times, t, side="right") - 1, 0, len(self._times) - 1)
        return np.rad2deg(self._angles[k])


def _experiment(name: str, time_scale: float = 1.0):
    from .experiment import load_experiment
    exp = load_experiment(Path(str(resources.files("softgrip.experiments") / f"{name}.toml")))
    for st in exp.steps:                 # --quick: same steps, shorter holds (for the front-door test)
        st.duration *= time_scale
    return exp


# Runs `experiments` on one emulated board with plant config `cfg` (firmware `settings` applied first); returns
# ({name: log path}, emulator statistics).
def _run_rig(cfg, settings: dict, experiments, out_dir: Path, suffix: str, rig: str, backend, speed,
             time_scale) -> tuple[dict[str, Path], object]:
    from .client import Device
    from .emulator import Emulator
    from .experiment import run_experiment
    from .plant import Plant
    from .settings_file import apply_settings

    paths: dict[str, Path] = {}
    with Emulator(backend=backend, speed=speed, plant=Plant(cfg)) as emu:
        emu.start_trace()
        angles = TraceAngles(emu)
        if emu.backend == "native":
            rig = rig.replace("in simavr (atmega2560, 16 MHz)", "core on the host (native backend)")
        print(f"emulated board ({emu.backend}) on {emu.port}: {rig}", file=sys.stderr)
        with Device.open(emu.port, timeout=20.0) as dev:
            if settings:
                apply_settings(dev, settings)
                dev.clear_faults()
            # Board time (firmware micros since its reset) -> emulated time: measured once, to a few ms.
            before = emu.emulated_time
            uptime = dev.status().uptime
            offset = (before + emu.emulated_time) / 2 - uptime

            def angle_source(batch):
                return angles.angles_at(np.array([t.time for t in batch]) + offset)

            meta = {"rig": rig, "plant_config": cfg.to_dict()}
            for name in experiments:
                exp = _experiment(name, time_scale)
                print(f"running {exp.name}: {exp.description}", file=sys.stderr)
                paths[name] = run_experiment(dev, exp, out_dir / f"{name}{suffix}.csv", meta=meta,
                                             angle_source=angle_source)
        stats = emu.stats()
    print(f"emulation: {stats.emulated_s:.1f} s emulated in {stats.wall_s:.1f} s ({stats.speed:.1f}x real time)",
          file=sys.stderr)
    return paths, stats


def run_demo(out_dir: Path, backend: str | None = None, speed: str = "realtime", time_scale: float = 1.0) -> dict[str, Path]:
    """Runs the demo; returns the paths it wrote."""
    from .emulator import rigs
    from .plant import PlantConfig

    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = PlantConfig()
    paths, stats = _run_rig(cfg, {}, ("bending_test", "grasp_test"), out_dir, "", RIG, backend, speed, time_scale)
    high_cfg, high_settings = rigs.plant_config(HIGH_RIG), rigs.settings(HIGH_RIG)
    high, high_stats = _run_rig(high_cfg, high_settings, ("bending_test",), out_dir, f"_{HIGH_RIG}",
                       f"{RIG}; rig {HIGH_RIG}: {RIG_LABELS[HIGH_RIG]}", backend, speed, time_scale)
    paths[f"bending_test_{HIGH_RIG}"] = high["bending_test"]
    paths.update(write_plots(out_dir, paths["bending_test"], paths["grasp_test"], cfg, high["bending_test"],
                             speeds={"default": stats.speed, HIGH_RIG: high_stats.speed}))
    return paths


def staircase_levels(log, hold_s: float = 1.0) -> list[dict]:
    """Per staircase level of a bending log: mean pressure (Pa gauge), setpoint (Pa gauge), ripple (Pa), drift (Pa/s)
    over its last hold_s (s), and whether it was met.
    """
    levels = []
    sp = log.setpoint[:, 0]
    change = np.flatnonzero(np.abs(np.diff(sp)) > 1e3) + 1
    bounds = np.r_[0, change, len(sp)]
    for a, b in zip(bounds[:-1], bounds[1:]):
        if b - a < 10 or sp[a] < 1e3:
            continue
        seg = slice(a, b)
        t = log.time[seg]
        last = (t >= t[-1] - hold_s)
        p = log.pressure[seg][last]
        slope = np.polyfit(t[last] - t[last][0], p, 1)[0] if last.sum() > 2 else np.zeros(p.shape[1])
        row = {"setpoint": float(sp[a]), "pressure": p.mean(axis=0), "ripple": p.std(axis=0), "slope": slope}
        row["met"] = step_met(row)
        if log.angle is not None:
            row["angle"] = log.angle[seg][last].mean(axis=0)
        levels.append(row)
    return levels


def step_met(level: dict) -> bool:
    """True when a staircase level held its setpoint: every channel's mean within 2 % (at least 5 kPa) and settled (its
    fitted drift over the last second below SETTLED_PA_S, Pa/s).
    """
    tol = max(5e3, 0.02 * level["setpoint"])
    return bool(np.all(np.abs(level["pressure"] - level["setpoint"]) <= tol) and
                np.all(np.abs(level["slope"]) <= SETTLED_PA_S))


def step_verdict(level: dict) -> str:
    """Why a level missed: "still rising (supply-limited)" or "below/above by X kPa"; "met" when it did not."""
    if level["met"]:
        return "met"
    if np.max(level["slope"]) > SETTLED_PA_S:
        return f"not met: still rising at {np.max(level['slope']) / 1e3:.0f} kPa/s (supply-limited)"
    err = float(np.mean(level["pressure"]) - level["setpoint"])
    return f"not met: {'above' if err > 0 else 'below'} by {abs(err) / 1e3:.0f} kPa"


def bounded_angle_deg(angle_rad) -> tuple[np.ndarray, np.ndarray]:
    """Bending angles (deg) from angles in rad, clipped to the reduced model's valid range; the mask says which were
    clipped.
    """
    deg = np.rad2deg(np.asarray(angle_rad, dtype=float))
    return np.minimum(deg, MODEL_RANGE_DEG), deg > MODEL_RANGE_DEG


def write_plots(out_dir: Path, bending: Path, grasp: Path, cfg, bending_high: Path | None = None,
                speeds: dict | None = None) -> dict[str, Path]:
    """Draws the demo's figures (tracking, bending angle, grasp capacity, overview) and summary from its logs into
    out_dir; returns their paths.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .logs import read_log
    from .plant.grasp import grasp_capacity
    from .plant.mechanics import bounded_angle, contact_pressure, geometry_arrays
    from .plots import plot_log

    out: dict[str, Path] = {}
    blog, glog = read_log(bending), read_log(grasp)
    hlog = read_log(bending_high) if bending_high else None
    out["tracking"] = plot_log(blog, out_dir / "bending_tracking.png",
                               f"bending test on the emulated board, {RIG_LABELS['default']}")
    if hlog is not None:
        out["tracking_high"] = plot_log(hlog, out_dir / f"bending_tracking_{HIGH_RIG}.png",
                                        f"bending test on the emulated board, {RIG_LABELS[HIGH_RIG]}")
    out["grasp_tracking"] = plot_log(glog, out_dir / "grasp_tracking.png", "grasp test on the emulated board")

    law = cfg.law()
    levels = staircase_levels(blog)
    high_levels = staircase_levels(hlog) if hlog is not None else []
    p_model = np.linspace(0, 0.5e6, 101)
    g = {k: v[0] for k, v in geometry_arrays(cfg.finger).items()}
    angle_rad, beyond = bounded_angle(g, p_model, law, cfg.mechanics.calibration)
    angle_model = np.rad2deg(np.asarray(angle_rad))
    p_contact = float(contact_pressure(g, law, cfg.mechanics.calibration))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(p_model[~beyond] / 1e6, angle_model[~beyond], color="0.3", lw=1, label="plant model, quasi-static")
    if beyond.any():
        ax.plot(p_model[beyond] / 1e6, angle_model[beyond], color="0.3", lw=1, ls=":")
    for lvls, marker, rig in ((levels, "o", "default"), (high_levels, "s", HIGH_RIG)):
        for ch in range(blog.channels if lvls else 0):
            a, clipped = bounded_angle_deg([lv["angle"][ch] for lv in lvls])
            ax.plot([lv["pressure"][ch] / 1e6 for lv in lvls], a, marker, ms=4, mfc="none" if rig != "default" else None,
                    label=f"ch{ch + 1}, {rig} rig (last 1 s of each step)")
    ax.set_ylim(0, MODEL_RANGE_DEG * 1.05)
    ax.set_xlabel("chamber pressure [MPa]")
    ax.set_ylabel("bending angle [deg]")
    ax.set_title("bending angle against pressure (simulated finger, final design of the paper)", fontsize=9)
    if np.isfinite(p_contact):
        ax.axvspan(p_contact / 1e6, p_model[-1] / 1e6, color="orange", alpha=0.08)
        ax.text(p_contact / 1e6, 10, " self-contact: the angle is bounded", fontsize=7)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    out["angle"] = out_dir / "bending_angle.png"
    fig.savefig(out["angle"], dpi=110)
    plt.close(fig)

    gmeta = glog.meta.get("experiment", {}).get("grasp", {})
    mass = float(gmeta.get("mass_kg", 0.3))
    # the experiment's grip pressure (a row left over from the previous experiment may show its setpoint)
    target = parse_pressure(gmeta["pressure"]) if "pressure" in gmeta else np.nanmax(glog.setpoint[:, 0])
    hold = np.abs(glog.setpoint[:, 0] - target) < 0.1 * target
    p_hold = float(np.nanmean(glog.pressure[hold])) if hold.any() else float("nan")
    cap_curve = np.array([grasp_capacity(cfg.finger, p, law, fingers=cfg.channels) for p in p_model])
    cap_hold = grasp_capacity(cfg.finger, p_hold, law, fingers=cfg.channels)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(p_model / 1e6, cap_curve * 1e3, color="C0", label=f"grasp capacity, {cfg.channels} fingers, friction 0.8")
    ax.axhline(mass * 1e3, color="C3", ls="--", label=f"load: {mass * 1e3:.0f} g (paper: beaker + water)")
    ax.plot([p_hold / 1e6], [cap_hold * 1e3], "ko", label=f"held at {p_hold / 1e3:.0f} kPa (emulated grasp test)")
    ax.set_xlabel("pressure [MPa]")
    ax.set_ylabel("largest mass held [g]")
    ax.set_title("grasp capacity (model) and the grasp test's holding pressure", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    out["grasp"] = out_dir / "grasp_capacity.png"
    fig.savefig(out["grasp"], dpi=110)
    plt.close(fig)
    out["overview"] = _overview(out_dir, blog, levels, p_model, angle_model, cap_curve, mass, p_hold, cap_hold, hlog)
    out["summary"] = _summary(out_dir, {"default": (levels, blog), HIGH_RIG: (high_levels, hlog)}, mass, p_hold,
                              cap_hold, speeds or {})
    return out


def _overview(out_dir, blog, levels, p_model, angle_model, cap_curve, mass, p_hold, cap_hold, hlog=None) -> Path:
    # One picture for the README: tracking on both rigs, angle against pressure, grasp capacity.
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8), gridspec_kw={"width_ratios": [2.2, 1, 1]})
    t = blog.time - blog.time[0]
    for ch in range(blog.channels):
        axes[0].plot(t, blog.pressure[:, ch] / 1e3, lw=0.9, label=f"ch{ch + 1} default rig")
    if hlog is not None:
        th = hlog.time - hlog.time[0]
        axes[0].plot(th, hlog.pressure[:, 0] / 1e3, lw=0.9, color="k", alpha=0.6, label=f"ch1 {HIGH_RIG} rig")
    axes[0].plot(t, blog.setpoint[:, 0] / 1e3, "k--", lw=0.8, label="setpoint")
    axes[0].set(xlabel="time [s]", ylabel="pressure [kPa]", title="bending test, 4 channels (emulated board)")
    axes[0].legend(fontsize=7, ncol=3)
    axes[1].plot(p_model / 1e6, angle_model, color="0.3", lw=1)
    axes[1].plot([lv["pressure"][0] / 1e6 for lv in levels], bounded_angle_deg([lv["angle"][0] for lv in levels])[0], "o")
    axes[1].set_ylim(0, MODEL_RANGE_DEG * 1.05)
    axes[1].set(xlabel="pressure [MPa]", ylabel="bending angle [deg]",
                title=f"angle vs pressure (simulated; clipped at {MODEL_RANGE_DEG:.0f} deg)")
    axes[2].plot(p_model / 1e6, cap_curve * 1e3)
    axes[2].axhline(mass * 1e3, color="C3", ls="--")
    axes[2].plot([p_hold / 1e6], [cap_hold * 1e3], "ko")
    axes[2].set(xlabel="pressure [MPa]", ylabel="largest mass held [g]", title=f"grasp capacity vs {mass * 1e3:.0f} g")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.title.set_fontsize(9)
    fig.tight_layout()
    path = out_dir / "demo_overview.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _summary(out_dir: Path, rig_levels: dict, mass, p_hold, cap_hold, speeds: dict) -> Path:
    lines = ["softgrip demo on the emulated board (simulated plant; not a hardware measurement)", "",
             "bending test (paper section 3, 0.1-0.5 MPa): last 1 s of each step, all channels; a step is met when",
             f"every channel is within 2 % (>= 5 kPa) of its setpoint and settled (drift < {SETTLED_PA_S / 1e3:.0f} kPa/s)"]
    for rig, (levels, log) in rig_levels.items():
        if log is None:
            continue
        lines += ["", f"{RIG_LABELS[rig]}:",
                  f"{'setpoint kPa':>12} {'pressure kPa (ch1..)':>34} {'ripple kPa (sd)':>24} {'angle deg':>24}  step"]
        for lv in levels:
            deg, clipped = bounded_angle_deg(lv["angle"])
            angles = " ".join(f"{'>' if c else ''}{a:.0f}".rjust(5) for a, c in zip(deg, clipped))
            lines.append(f"{lv['setpoint'] / 1e3:12.0f} {' '.join(f'{p / 1e3:7.1f}' for p in lv['pressure']):>34} "
                         f"{' '.join(f'{r / 1e3:5.2f}' for r in lv['ripple']):>24} {angles:>24}  {step_verdict(lv)}")
        if any(np.any(bounded_angle_deg(lv["angle"])[1]) for lv in levels):
            lines.append(f"{'':12} angles shown as >{MODEL_RANGE_DEG:.0f}: past one turn, beyond the plot")
        lines.append(f"frames recorded: {len(log)}, lost on the link: {log.frames_lost}")
        if speeds.get(rig, 1.0) < 0.95:   # the experiment is timed by the host clock: its holds shrank
            lines.append(f"WARNING: the emulation ran at {speeds[rig]:.2f}x real time (a busy machine), so each hold "
                         "lasted less emulated time than the experiment asks: these steps are not representative")
    lines += ["", "which rig met which step:",
              f"{'setpoint kPa':>12} " + " ".join(f"{rig:>14}" for rig, (_, log) in rig_levels.items() if log is not None)]
    setpoints = sorted({lv["setpoint"] for levels, _ in rig_levels.values() for lv in levels})
    for sp in setpoints:
        cells = []
        for levels, log in rig_levels.values():
            if log is None:
                continue
            lv = next((x for x in levels if abs(x["setpoint"] - sp) < 1e3), None)
            cells.append("-" if lv is None else ("met" if lv["met"] else "NOT MET"))
        lines.append(f"{sp / 1e3:12.0f} " + " ".join(f"{c:>14}" for c in cells))
    lines += ["", f"grasp check (default rig): {mass * 1e3:.0f} g at {p_hold / 1e3:.0f} kPa -> capacity "
              f"{cap_hold * 1e3:.0f} g: " + ("HOLDS" if cap_hold >= mass else "DOES NOT HOLD")]
    path = out_dir / "summary.txt"
    path.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return path


def main(argv=None) -> int:
    """The softgrip-demo command: runs the demo and lists what it wrote; returns the exit status."""
    ap = argparse.ArgumentParser(prog="softgrip-demo", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="build/demo", help="folder for logs and plots (default build/demo)")
    ap.add_argument("--backend", choices=["avr", "native"], default=None, help="default: avr where simavr is installed")
    ap.add_argument("--quick", action="store_true", help="the same experiments with holds a quarter as long")
    ap.add_argument("--speed", default="realtime",
                    help="realtime (default; experiments are timed by the host clock) or a factor such as 2")
    args = ap.parse_args(argv)
    t0 = time.monotonic()
    try:
        paths = run_demo(Path(args.out), args.backend, args.speed, 0.25 if args.quick else 1.0)
    except SoftgripError as exc:
        print(f"softgrip demo: error: {exc}", file=sys.stderr)
        return 2
    print(f"\ndone in {time.monotonic() - t0:.0f} s; wrote:")
    for key, p in paths.items():
        print(f"  {key:<15} {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
