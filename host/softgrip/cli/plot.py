"""`softgrip plot LOG`: a PNG overview of a log."""
from __future__ import annotations

from pathlib import Path

from ..logs import read_log


def register(sub) -> None:
    """Adds the `plot` command and its options to the subparsers."""
    p = sub.add_parser("plot", help="plot a log to PNG (pressure, setpoint, duty, faults, bending angle)")
    p.add_argument("log", help="a softgrip CSV log")
    p.add_argument("-o", "--out", default=None, help="PNG to write (default: LOG with .png)")
    p.set_defaults(func=run)


def run(args) -> int:
    """`plot`: writes the PNG and prints its path; args: the parsed command line; returns the exit status."""
    from ..plots import plot_log
    log = read_log(args.log)
    out = Path(args.out) if args.out else Path(args.log).with_suffix(".png")
    print(plot_log(log, out))
    return 0
