"""`softgrip stream`: live telemetry as a terminal table or a live plot."""
from __future__ import annotations

import sys
import time

from .. import protocol as P
from ..client import fault_names
from ..errors import SoftgripError
from ._common import open_device


def register(sub) -> None:
    """Adds the `stream` command and its options to the subparsers."""
    p = sub.add_parser("stream", help="show live telemetry (a table, or --plot for a live plot)")
    p.add_argument("--plot", action="store_true", help="live matplotlib plot (refreshed >= 10 Hz)")
    p.add_argument("--rate", type=float, default=100.0, help="telemetry rate in Hz (default 100)")
    p.add_argument("--seconds", type=float, default=None, help="stop after this long")
    p.add_argument("--window", type=float, default=10.0, help="plot window in s")
    p.set_defaults(func=run)


def format_row(t) -> str:
    """Formats one telemetry frame as a table row (time s, pressures and setpoints kPa, duty %)."""
    cells = []
    for p, sp, d, m in zip(t.pressure, t.setpoint, t.duty, t.mode):
        mode = P.Mode(m).name[:4] if m in P.Mode._value2member_map_ else str(m)
        cells.append(f"{p / 1e3:7.1f} {sp / 1e3:6.1f} {d * 100:5.1f}% {mode:<4}")
    faults = ",".join(fault_names(t.faults)) or "-"
    pump = "on " if t.flags & 1 else "off"
    return f"{t.time:10.3f} | " + " | ".join(cells) + f" | pump {pump} | {faults}"


def header(n: int) -> str:
    """The table header for n channels."""
    cols = " | ".join(f"ch{i} kPa   set  duty  mode".ljust(27) for i in range(1, n + 1))
    return f"{'time s':>10} | {cols} | pump     | faults"


def run(args) -> int:
    """`stream`: streams until Ctrl-C or --seconds; args: the parsed command line; returns the exit status."""
    if not 1 <= args.rate <= 1000:
        raise SoftgripError("--rate must be 1..1000 Hz")
    with open_device(args) as dev:
        dev.drain_telemetry()
        dev.set_telemetry_rate(args.rate)
        try:
            if args.plot:
                from ..live_plot import LivePlot
                LivePlot(dev, window=args.window).run(args.seconds)
            else:
                _table(dev, args.seconds)
        except KeyboardInterrupt:
            pass
        finally:
            try:
                dev.set_telemetry_rate(0)
            except SoftgripError:
                pass
    return 0


def _table(dev, seconds) -> None:
    print(header(dev.channels))
    t0 = time.monotonic()
    last_print = 0.0
    latest = None
    while seconds is None or time.monotonic() - t0 < seconds:
        t = dev.read_telemetry(timeout=0.1)
        if t is not None:
            latest = t
        now = time.monotonic()
        if latest is not None and now - last_print >= 0.1:   # 10 rows/s: readable, whatever the rate
            print(format_row(latest), flush=True)
            latest, last_print = None, now
        dev.drain_telemetry() if dev.telemetry.qsize() > 1000 else None
    sys.stdout.flush()
