"""`softgrip run EXPERIMENT.toml`: a scripted experiment, recorded as it goes."""
from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

from ..errors import SoftgripError
from ..experiment import load_experiment, run_experiment
from ._common import open_device


def register(sub) -> None:
    """Adds the `run` command and its options to the subparsers."""
    p = sub.add_parser("run", help="run a scripted experiment (steps, ramps, holds, sines, trajectories) and record it")
    p.add_argument("experiment", help="EXPERIMENT.toml, or a shipped one: " + ", ".join(shipped()))
    p.add_argument("-o", "--out", default=None, help="log to write (default: EXPERIMENT-<time>.csv)")
    p.add_argument("--plot", action="store_true", help="also write a PNG of the log")
    p.add_argument("--check", action="store_true", help="only read and check the file")
    p.set_defaults(func=run)


def shipped() -> list[str]:
    """Names of the experiments shipped with softgrip."""
    return sorted(p.name[:-len(".toml")] for p in resources.files("softgrip.experiments").iterdir()
                  if p.name.endswith(".toml"))


def _resolve(name: str) -> Path:
    p = Path(name)
    if p.exists() or p.suffix == ".toml":
        return p
    if name in shipped():
        return Path(str(resources.files("softgrip.experiments") / f"{name}.toml"))
    raise SoftgripError(f"no experiment {name!r}: give a .toml file or one of {', '.join(shipped())}")


def run(args) -> int:
    """`run`: runs (or checks) an experiment; args: the parsed command line; returns the exit status."""
    path = _resolve(args.experiment)
    exp = load_experiment(path)
    if args.check:
        print(f"{path}: {len(exp.steps)} steps, {exp.duration:.1f} s, telemetry {exp.telemetry_rate:g} Hz")
        return 0
    import time
    out = Path(args.out) if args.out else Path(f"{path.stem}-{time.strftime('%Y%m%d-%H%M%S')}.csv")
    with open_device(args) as dev:
        log_path = run_experiment(dev, exp, out)
    print(f"wrote {log_path}", file=sys.stderr)
    if args.plot:
        from ..logs import read_log
        from ..plots import plot_log
        print(f"wrote {plot_log(read_log(log_path), log_path.with_suffix('.png'))}", file=sys.stderr)
    print(log_path)
    return 0
