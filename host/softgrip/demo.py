"""The main job on the embedded default: the paper's bending test and a grasp check on the emulated board.

    python -m softgrip.demo [--out build/demo] [--backend avr|native] [--speed max|realtime]

Starts the emulated board (the real firmware in simavr, closed through the simulated fingers), runs the paper's
bending test (0.1-0.5 MPa on four channels) and the grasp test through the same client a real rig uses, records
both logs, and writes the plots. Every figure comes from the emulated board and the simulated plant, never from
hardware; the logs' sidecars say so.
"""
from __future__ import annotations

import argparse
import sys
import time
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import SoftgripError

RIG = ("emulated board: softgrip firmware in simavr (atmega2560, 16 MHz) on a pty, closed through the simulated "
       "plant softgrip.plant (paper final design, default pneumatics); bending angles are the simulated finger's")


class AngleTap:
    """Wraps a Plant and keeps (time, angle) of every step so log rows can carry the finger's bending angle."""

    def __init__(self, plant):
        self._plant = plant
        self.times: list[float] = []
        self.angles: list[np.ndarray] = []

    def __getattr__(self, name):
        return getattr(self._plant, name)

    def step(self, dt, valves, pump, exhaust=None):
        out = self._plant.step(dt, valves, pump, exhaust)
        self.times.append(out.time)
        self.angles.append(out.angle.copy())
        return out

    # Bending angles (deg) at plant times t (s), from the nearest earlier step.
    def angles_at(self, t) -> np.ndarray:
        times = np.asarray(self.times)
        k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
        return np.rad2deg(np.asarray(self.angles)[k])


def _experiment(name: str, time_scale: float = 1.0):
    from .experiment import load_experiment
    exp = load_experiment(Path(str(resources.files("softgrip.experiments") / f"{name}.toml")))
    for st in exp.steps:                 # --quick: same steps, shorter holds (for the front-door test)
        st.duration *= time_scale
    return exp


# Runs the demo; returns the paths it wrote.
def run_demo(out_dir: Path, backend: str | None = None, speed: str = "realtime", time_scale: float = 1.0) -> dict[str, Path]:
    from .client import Device
    from .emulator import Emulator
    from .experiment import run_experiment
    from .plant import Plant, PlantConfig

    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = PlantConfig()
    tap = AngleTap(Plant(cfg))
    paths: dict[str, Path] = {}
    with Emulator(backend=backend, speed=speed, plant=tap) as emu:
        print(f"emulated board ({emu.backend}) on {emu.port}", file=sys.stderr)
        with Device.open(emu.port, timeout=20.0) as dev:
            # Board time (firmware micros since its reset) -> plant time: measured once, to a few ms.
            plant_t = tap.times[-1] if tap.times else 0.0
            offset = plant_t - dev.status().uptime

            def angle_source(batch):
                return tap.angles_at(np.array([t.time for t in batch]) + offset)

            meta = {"rig": RIG, "plant_config": cfg.to_dict()}
            for name in ("bending_test", "grasp_test"):
                exp = _experiment(name, time_scale)
                print(f"running {exp.name}: {exp.description}", file=sys.stderr)
                paths[name] = run_experiment(dev, exp, out_dir / f"{name}.csv", meta=meta, angle_source=angle_source)
        stats = emu.stats()
    print(f"emulation: {stats.emulated_s:.1f} s emulated in {stats.wall_s:.1f} s ({stats.speed:.1f}x real time)",
          file=sys.stderr)
    paths.update(write_plots(out_dir, paths["bending_test"], paths["grasp_test"], cfg))
    return paths


# Per staircase level of a bending log: mean pressure (Pa), setpoint (Pa) and angle (rad) over its last second.
def staircase_levels(log, hold_s: float = 1.0) -> list[dict]:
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
        if log.angle is not None:
            row["angle"] = log.angle[seg][last].mean(axis=0)
        levels.append(row)
    return levels


def write_plots(out_dir: Path, bending: Path, grasp: Path, cfg) -> dict[str, Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .logs import read_log
    from .plant.grasp import grasp_capacity
    from .plant.mechanics import bounded_angle, contact_pressure, geometry_arrays
    from .plots import plot_log

    out: dict[str, Path] = {}
    blog, glog = read_log(bending), read_log(grasp)
    out["tracking"] = plot_log(blog, out_dir / "bending_tracking.png", "bending test on the emulated board")
    out["grasp_tracking"] = plot_log(glog, out_dir / "grasp_tracking.png", "grasp test on the emulated board")

    law = cfg.law()
    levels = staircase_levels(blog)
    p_model = np.linspace(0, 0.5e6, 101)
    g = {k: v[0] for k, v in geometry_arrays(cfg.finger).items()}
    angle_model = np.rad2deg(np.asarray(bounded_angle(g, p_model, law, cfg.mechanics.calibration)[0]))
    p_contact = float(contact_pressure(g, law, cfg.mechanics.calibration))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(p_model / 1e6, angle_model, color="0.3", lw=1, label="plant model, quasi-static")
    for ch in range(blog.channels):
        ax.plot([lv["pressure"][ch] / 1e6 for lv in levels], [np.rad2deg(lv["angle"][ch]) for lv in levels],
                "o", ms=5, label=f"ch{ch + 1}, emulated test (last 1 s of each step)")
    ax.set_xlabel("chamber pressure [MPa]")
    ax.set_ylabel("bending angle [deg]")
    ax.set_title("bending angle against pressure (simulated finger, final design of the paper)", fontsize=9)
    if np.isfinite(p_contact):
        ax.axvspan(p_contact / 1e6, p_model[-1] / 1e6, color="orange", alpha=0.08)
        ax.text(p_contact / 1e6, 10, " self-contact: the angle is bounded", fontsize=7)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    out["angle"] = out_dir / "bending_angle.png"
    fig.savefig(out["angle"], dpi=110)
    plt.close(fig)

    gmeta = glog.meta.get("experiment", {}).get("grasp", {})
    mass = float(gmeta.get("mass_kg", 0.3))
    hold = glog.setpoint[:, 0] > 0.9 * np.nanmax(glog.setpoint[:, 0])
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
    out["overview"] = _overview(out_dir, blog, levels, p_model, angle_model, cap_curve, mass, p_hold, cap_hold)
    out["summary"] = _summary(out_dir, levels, mass, p_hold, cap_hold, blog)
    return out


def _overview(out_dir, blog, levels, p_model, angle_model, cap_curve, mass, p_hold, cap_hold) -> Path:
    # One picture for the README: tracking, angle against pressure, grasp capacity.
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8), gridspec_kw={"width_ratios": [2.2, 1, 1]})
    t = blog.time - blog.time[0]
    for ch in range(blog.channels):
        axes[0].plot(t, blog.pressure[:, ch] / 1e3, lw=0.9, label=f"ch{ch + 1}")
    axes[0].plot(t, blog.setpoint[:, 0] / 1e3, "k--", lw=0.8, label="setpoint")
    axes[0].set(xlabel="time [s]", ylabel="pressure [kPa]", title="bending test, 4 channels (emulated board)")
    axes[0].legend(fontsize=7, ncol=5)
    axes[1].plot(p_model / 1e6, angle_model, color="0.3", lw=1)
    axes[1].plot([lv["pressure"][0] / 1e6 for lv in levels], [np.rad2deg(lv["angle"][0]) for lv in levels], "o")
    axes[1].set(xlabel="pressure [MPa]", ylabel="bending angle [deg]", title="angle vs pressure (simulated finger)")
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


def _summary(out_dir: Path, levels, mass, p_hold, cap_hold, blog) -> Path:
    lines = ["softgrip demo on the emulated board (simulated plant; not a hardware measurement)", "",
             "bending test: last 1 s of each step, all channels",
             f"{'setpoint kPa':>12} {'pressure kPa (ch1..)':>40} {'ripple kPa (sd)':>24} {'angle deg':>30}"]
    for lv in levels:
        rising = " still rising (pump-limited)" if np.max(lv["slope"]) > 5e3 else ""
        lines.append(f"{lv['setpoint'] / 1e3:12.0f} {' '.join(f'{p / 1e3:7.1f}' for p in lv['pressure']):>40} "
                     f"{' '.join(f'{r / 1e3:5.2f}' for r in lv['ripple']):>24} "
                     f"{' '.join(f'{np.rad2deg(a):6.0f}' for a in lv['angle']):>30}{rising}")
    lines += ["", f"frames recorded: {len(blog)}, lost on the link: {blog.frames_lost}", "",
              f"grasp check: {mass * 1e3:.0f} g at {p_hold / 1e3:.0f} kPa -> capacity {cap_hold * 1e3:.0f} g: "
              + ("HOLDS" if cap_hold >= mass else "DOES NOT HOLD")]
    path = out_dir / "summary.txt"
    path.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return path


def main(argv=None) -> int:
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
