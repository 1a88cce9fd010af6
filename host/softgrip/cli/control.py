"""Board commands that change what the channels do: set, duty, vent, stop, clear."""
from __future__ import annotations

from ..errors import SoftgripError
from ..units import parse_pressure
from ._common import channel_arg, open_device


def register(sub) -> None:
    """Adds the `set`, `duty`, `vent`, `stop` and `clear` commands to the subparsers."""
    p = sub.add_parser("set", help="closed-loop pressure setpoint, e.g. `softgrip set 2 50kPa` or `set all 0.1MPa`")
    p.add_argument("channel", type=channel_arg, help="channel 1..n or 'all'")
    p.add_argument("pressure", help="gauge pressure with unit: Pa, kPa, MPa, bar, psi (a bare number is kPa)")
    p.set_defaults(func=cmd_set)

    p = sub.add_parser("duty", help="open-loop valve PWM duty, e.g. `softgrip duty 1 40`")
    p.add_argument("channel", type=channel_arg)
    p.add_argument("percent", type=float, help="0..100")
    p.set_defaults(func=cmd_duty)

    p = sub.add_parser("vent", help="open channels to exhaust (all when no channel is given)")
    p.add_argument("channel", type=channel_arg, nargs="?", default="all")
    p.set_defaults(func=cmd_vent)

    p = sub.add_parser("stop", help="e-stop: vent everything and latch until `softgrip clear`")
    p.set_defaults(func=cmd_stop)

    p = sub.add_parser("clear", help="clear latched faults and the e-stop latch (channels stay vented)")
    p.set_defaults(func=cmd_clear)


def cmd_set(args) -> int:
    """`set`: sets a pressure setpoint (PID mode; kPa when no unit is given); args: the parsed command line; returns the
    exit status.
    """
    pa = parse_pressure(args.pressure)
    if pa < 0:
        raise SoftgripError(f"pressure {args.pressure} is below atmospheric; softgrip controls gauge pressure >= 0")
    with open_device(args) as dev:
        dev.set_pressure(args.channel, pa)
        print(f"channel {args.channel}: setpoint {pa / 1e3:.1f} kPa")
    return 0


def cmd_duty(args) -> int:
    """`duty`: sets an open-loop valve duty, given in percent; args: the parsed command line; returns the exit status.
    """
    if not 0 <= args.percent <= 100:
        raise SoftgripError(f"duty {args.percent:g} % is outside 0..100 %")
    with open_device(args) as dev:
        dev.set_duty(args.channel, args.percent / 100.0)
        print(f"channel {args.channel}: duty {args.percent:g} %")
    return 0


def cmd_vent(args) -> int:
    """`vent`: vents channels; args: the parsed command line; returns the exit status."""
    with open_device(args) as dev:
        dev.vent(args.channel)
        print(f"channel {args.channel}: venting")
    return 0


def cmd_stop(args) -> int:
    """`stop`: latches the e-stop; args: the parsed command line; returns the exit status."""
    with open_device(args) as dev:
        dev.estop()
        print("e-stop latched: all channels venting, pump off; `softgrip clear` releases it")
    return 0


def cmd_clear(args) -> int:
    """`clear`: clears latched faults; args: the parsed command line; returns the exit status."""
    with open_device(args) as dev:
        dev.clear_faults()
        faults = dev.status().fault_names()
        print("faults cleared" + (f"; still present: {', '.join(faults)}" if faults else ""))
    return 0
