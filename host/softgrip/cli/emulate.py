"""`softgrip emulate`: the emulated board on a pseudo-terminal, closed through the simulated fingers."""
from __future__ import annotations

import signal
import sys
import threading

from ..emulator import FAULTS, Emulator, parse_fault
from ..emulator.backends import BACKENDS
from ..errors import SoftgripError


def register(sub) -> None:
    """Adds the `emulate` command and its options to the subparsers."""
    p = sub.add_parser("emulate", help="run the emulated board on a pseudo-terminal (prints the port)")
    p.add_argument("--backend", choices=BACKENDS, default=None,
                   help="avr: the real firmware ELF in simavr (default where simavr is installed); "
                        "native: the firmware core compiled for this machine")
    p.add_argument("--link", metavar="PATH", help="also make PATH a symlink to the pty (e.g. /tmp/softgrip)")
    p.add_argument("--speed", default="realtime",
                   help="realtime (default), max, or a factor of real time such as 4")
    p.add_argument("--fault", action="append", default=[], metavar="SPEC",
                   help=f"inject a fault at start: NAME[:CH][,key=value]; NAME is one of {', '.join(FAULTS)}")
    p.add_argument("--bootloader", action="store_true",
                   help="boot the Mega's stk500v2 bootloader first, so `softgrip flash --port PTY` works")
    p.add_argument("--erased", action="store_true", help="with --bootloader: start with an empty flash")
    p.add_argument("--plant", metavar="RIG.toml", help="plant configuration (default: the paper's rig)")
    p.add_argument("--firmware", metavar="FILE", help="firmware ELF (or HEX with --bootloader) instead of the build")
    p.add_argument("--stats", action="store_true", help="print tick cost and speed every 5 s")
    p.set_defaults(func=run)


def run(args) -> int:
    """`emulate`: runs the emulator until Ctrl-C (or SIGTERM), printing the port first; args: the parsed command line;
    returns the exit status.
    """
    faults = [parse_fault(f) for f in args.fault]
    emu = Emulator(backend=args.backend, speed=args.speed, plant_config=args.plant, faults=faults,
                   link=args.link, bootloader=args.bootloader, firmware=args.firmware, preload=not args.erased)
    try:
        emu.start()
    except FileExistsError as exc:
        raise SoftgripError(str(exc)) from None
    done = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: done.set())
    try:
        where = f" (also {args.link})" if args.link else ""
        print(f"softgrip emulated board ({emu.backend}, {args.speed}) on {emu.port}{where}", flush=True)
        print(f"  try: softgrip --port {emu.port} info", file=sys.stderr, flush=True)
        while not done.wait(5.0 if args.stats else 0.5):
            emu.raise_if_failed()
            if args.stats:
                s = emu.stats()
                print(f"t={s.emulated_s:.1f} s  speed {s.speed:.2f}x  tick mean {s.tick_mean_cycles:.0f} "
                      f"max {s.tick_max_cycles} cycles  load {100 * s.cpu_load:.1f} %", file=sys.stderr, flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        emu.close()
    return 0
