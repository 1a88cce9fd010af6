"""`softgrip record OUT`: every telemetry frame at full rate into a log (CSV + JSON sidecar)."""
from __future__ import annotations

import sys
import time

from ..errors import SoftgripError
from ..recording import Recorder
from ._common import open_device


def register(sub) -> None:
    """Adds the `record` command and its options to the subparsers."""
    p = sub.add_parser("record", help="record every telemetry frame into OUT.csv (+ OUT.csv.json)")
    p.add_argument("out", help="log file to write (CSV)")
    p.add_argument("--seconds", type=float, default=None, help="stop after this long (default: until Ctrl-C)")
    p.add_argument("--rate", type=float, default=500.0, help="telemetry rate in Hz (default 500)")
    p.add_argument("--rig", default=None, help="free-text rig description stored in the sidecar")
    p.set_defaults(func=run)


def run(args) -> int:
    """`record`: records until the time is up or Ctrl-C; every received frame ends up in the log; args: the parsed
    command line; returns the exit status.
    """
    if args.seconds is not None and args.seconds <= 0:
        raise SoftgripError("--seconds must be positive")
    if not 1 <= args.rate <= 1000:
        raise SoftgripError("--rate must be 1..1000 Hz")
    with open_device(args) as dev:
        rec = Recorder(dev, args.out, args.rate, {"rig": args.rig, "command": "record"})
        interrupted = False
        t0 = time.monotonic()
        try:
            while args.seconds is None or time.monotonic() - t0 < args.seconds:
                rec.pump(0.1)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            rec.close(interrupted=interrupted)
        print(f"wrote {rec.writer.path}: {rec.frames} frames, {rec.writer.gaps} lost on the link"
              + (" (stopped by Ctrl-C)" if interrupted else ""), file=sys.stderr)
    return 0  # Ctrl-C is the normal way to end an open-ended recording
