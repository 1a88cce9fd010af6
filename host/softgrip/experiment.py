"""Scripted experiments (EXPERIMENT.toml): steps, ramps, holds, sines and trajectories per channel.

An experiment is read and fully checked before anything moves; running it records every telemetry frame.
Ramps, sines and trajectories run on the board's TRAJECTORY mode, so their timing does not depend on USB.
"""
from __future__ import annotations

import math
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import SoftgripError
from .protocol.generated import TRAJECTORY_POINTS
from .units import FREQUENCY, parse_duration, parse_mass, parse_pressure, parse_quantity

ACTIONS = ("set", "ramp", "hold", "sine", "trajectory", "duty", "vent", "staircase")


@dataclass
class Step:
    """One step of an experiment: an action on some channels for a duration (s), with its pressures (Pa gauge), duty
    (0..1) or points ((s, Pa gauge)).
    """
    action: str
    channels: list[int] | str             # 1-based channel numbers or "all"
    duration: float                       # s
    pressure: float | None = None         # Pa (set)
    start: float | None = None            # Pa (ramp: None = where the channel is)
    end: float | None = None              # Pa (ramp)
    duty: float | None = None             # 0..1
    points: list[tuple[float, float]] = field(default_factory=list)   # (s, Pa), trajectory and sine
    loops: int = 1
    label: str = ""


@dataclass
class Experiment:
    """An experiment file read and checked: its name, description, telemetry rate (Hz), steps and metadata."""
    name: str
    description: str
    telemetry_rate: float
    steps: list[Step]
    meta: dict
    source: str = ""

    @property
    def duration(self) -> float:
        """Total duration of the steps, s."""
        return sum(s.duration for s in self.steps)


def _where(path, i: int | None) -> str:
    return f"{path}: step {i + 1}" if i is not None else str(path)


def _channels(value, where: str):
    if value is None or value == "all":
        return "all"
    if isinstance(value, int):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(c, int) and c >= 1 for c in value):
        raise SoftgripError(f"{where}: channels must be 'all', a channel number or a list of them")
    return value


def _need(step: dict, key: str, where: str):
    if key not in step:
        raise SoftgripError(f"{where}: '{step.get('action')}' needs '{key}'")
    return step[key]


def _p(text, where: str) -> float:
    try:
        pa = parse_pressure(text)
    except SoftgripError as exc:
        raise SoftgripError(f"{where}: {exc}") from None
    if pa < 0:
        raise SoftgripError(f"{where}: pressure {text} is below atmospheric")
    return pa


def _t(text, where: str) -> float:
    try:
        s = parse_duration(text)
    except SoftgripError as exc:
        raise SoftgripError(f"{where}: {exc}") from None
    if s <= 0:
        raise SoftgripError(f"{where}: duration {text} must be positive")
    return s


def load_experiment(path: str | Path) -> Experiment:
    """Reads and checks an experiment file (pressures in kPa by default, durations in s, converted to SI); every problem
    is one line naming the step.
    """
    path = Path(path)
    try:
        text = path.read_text()
        doc = tomllib.loads(text)
    except OSError as exc:
        raise SoftgripError(f"cannot read {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise SoftgripError(f"{path}: not valid TOML ({exc})") from None
    head = doc.get("experiment", {})
    default_ch = _channels(head.get("channels"), str(path))
    rate = float(head.get("telemetry_rate", 200))
    if not 1 <= rate <= 1000:
        raise SoftgripError(f"{path}: telemetry_rate must be 1..1000 Hz")
    raw_steps = doc.get("steps")
    if not raw_steps:
        raise SoftgripError(f"{path}: no [[steps]]")
    steps: list[Step] = []
    for i, st in enumerate(raw_steps):
        where = _where(path, i)
        action = st.get("action")
        if action not in ACTIONS:
            raise SoftgripError(f"{where}: action must be one of {', '.join(ACTIONS)}, not {action!r}")
        ch = _channels(st.get("channels", default_ch), where)
        label = st.get("label", "")
        if action == "staircase":
            hold = _t(_need(st, "hold", where), where)
            for p in _need(st, "pressures", where):
                pa = _p(p, where)
                steps.append(Step("set", ch, hold, pressure=pa, label=label or f"{pa / 1e3:g} kPa"))
            continue
        if action == "set":
            pa = _p(_need(st, "pressure", where), where)
            steps.append(Step("set", ch, _t(st.get("duration", "0.001s"), where), pressure=pa, label=label))
        elif action == "hold":
            steps.append(Step("hold", ch, _t(_need(st, "duration", where), where), label=label))
        elif action == "vent":
            steps.append(Step("vent", ch, _t(st.get("duration", "0.001s"), where), label=label))
        elif action == "duty":
            d = float(_need(st, "percent", where))
            if not 0 <= d <= 100:
                raise SoftgripError(f"{where}: percent must be 0..100")
            steps.append(Step("duty", ch, _t(_need(st, "duration", where), where), duty=d / 100, label=label))
        elif action == "ramp":
            start = _p(st["from"], where) if "from" in st else None
            steps.append(Step("ramp", ch, _t(_need(st, "duration", where), where), start=start,
                              end=_p(_need(st, "to", where), where), label=label))
        elif action == "sine":
            mean = _p(_need(st, "mean", where), where)
            amp = _p(_need(st, "amplitude", where), where)
            if amp > mean:
                raise SoftgripError(f"{where}: amplitude larger than mean would ask for negative pressure")
            freq = parse_quantity(_need(st, "frequency", where), FREQUENCY, "Hz", "frequency")
            cycles = int(st.get("cycles", 1))
            if freq <= 0 or cycles < 1:
                raise SoftgripError(f"{where}: frequency must be positive and cycles >= 1")
            n = min(TRAJECTORY_POINTS - 1, max(8, int(st.get("points_per_cycle", 32))))
            period = 1.0 / freq
            pts = [(k * period / n, mean + amp * math.sin(2 * math.pi * k / n)) for k in range(n + 1)]
            steps.append(Step("sine", ch, period * cycles, points=pts, loops=cycles, label=label))
        elif action == "trajectory":
            pts = []
            for k, pt in enumerate(_need(st, "points", where)):
                if not isinstance(pt, list) or len(pt) != 2:
                    raise SoftgripError(f"{where}: point {k + 1} must be [time, pressure]")
                pts.append((parse_duration(pt[0]), _p(pt[1], where)))
            times = np.array([p[0] for p in pts])
            if len(pts) > TRAJECTORY_POINTS:
                raise SoftgripError(f"{where}: {len(pts)} points; the board holds {TRAJECTORY_POINTS}")
            if times[0] < 0 or np.any(np.diff(times) <= 0):
                raise SoftgripError(f"{where}: point times must start at >= 0 and increase")
            loops = int(st.get("loops", 1))
            steps.append(Step("trajectory", ch, float(times[-1]) * max(loops, 1), points=pts, loops=loops,
                              label=label))
    meta = {k: v for k, v in doc.items() if k not in ("steps",)}
    grasp = doc.get("grasp")
    if grasp and "mass" in grasp:
        meta["grasp"] = {**grasp, "mass_kg": parse_mass(grasp["mass"])}
    return Experiment(name=head.get("name", path.stem), description=head.get("description", ""),
                      telemetry_rate=rate, steps=steps, meta=meta, source=text)


class Progress:
    """A one-line progress bar on stderr."""

    def __init__(self, total: float, stream=sys.stderr):
        self.total = max(total, 1e-9)
        self.stream = stream
        self.tty = stream.isatty()
        self._last = -1.0

    def show(self, elapsed: float, text: str) -> None:
        """Draws the bar at elapsed (s) of the total with a short text (on a non-terminal, every 10 %)."""
        frac = min(1.0, elapsed / self.total)
        if not self.tty and frac - self._last < 0.1 and frac < 1.0:
            return
        self._last = frac
        bar = "#" * int(frac * 30)
        line = f"[{bar:<30}] {frac * 100:5.1f}% {elapsed:6.1f}/{self.total:.1f} s  {text}"
        self.stream.write(("\r" + line.ljust(100)) if self.tty else line + "\n")
        self.stream.flush()

    def done(self) -> None:
        """Ends the bar's line on a terminal."""
        if self.tty:
            self.stream.write("\n")


def run_experiment(dev, exp: Experiment, out: str | Path, meta: dict | None = None, angle_source=None,
                   progress: bool = True) -> Path:
    """Runs an experiment on an open device, recording into `out`; returns the Recorder's log path."""
    from .recording import Recorder

    n = dev.channels
    for i, st in enumerate(exp.steps):
        if st.channels != "all" and any(c > n for c in st.channels):
            raise SoftgripError(f"step {i + 1}: the board has channels 1..{n}")
    setpoint = {c: 0.0 for c in range(1, n + 1)}
    bar = Progress(exp.duration) if progress else None
    dev.start_session()
    rec = Recorder(dev, out, exp.telemetry_rate, {"experiment": {"name": exp.name, "description": exp.description,
                                                                 "source": exp.source, **exp.meta}, **(meta or {})},
                   angle_source=angle_source)
    elapsed0 = time.monotonic()
    interrupted = False
    try:
        t_step = 0.0
        for i, st in enumerate(exp.steps):
            chans = list(range(1, n + 1)) if st.channels == "all" else st.channels
            _start_step(dev, st, chans, setpoint)
            t_step += st.duration
            text = f"step {i + 1}/{len(exp.steps)} {st.action} {st.label}".rstrip()
            while (el := time.monotonic() - elapsed0) < t_step:
                rec.pump(min(0.05, t_step - el))
                if bar:
                    bar.show(el, text)
        if bar:
            bar.show(exp.duration, "done")
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        try:
            dev.vent()
        except SoftgripError:
            pass
        rec.close(interrupted=interrupted)
        if bar:
            bar.done()
    return rec.writer.path


def _start_step(dev, st: Step, chans: list[int], setpoint: dict) -> None:
    # Issues the commands that begin one step on its channels.
    if st.action == "set":
        for c in chans:
            dev.set_pressure(c, st.pressure)
            setpoint[c] = st.pressure
    elif st.action == "vent":
        for c in chans:
            dev.vent(c)
            setpoint[c] = 0.0
    elif st.action == "duty":
        for c in chans:
            dev.set_duty(c, st.duty)
    elif st.action in ("ramp", "sine", "trajectory"):
        for c in chans:
            # Leaves a finished (or, with USB jitter, just-finishing) profile for PID at the same setpoint,
            # so the board accepts the new points instead of answering BUSY.
            dev.set_pressure(c, setpoint[c])
            if st.action == "ramp":
                p0 = setpoint[c] if st.start is None else st.start
                pts = [(0.0, p0), (st.duration, st.end)]
            else:
                pts = st.points
            dev.load_trajectory(c, [p[0] for p in pts], [p[1] for p in pts])
            setpoint[c] = pts[-1][1]
        dev.start_trajectory(chans, loops=st.loops)
