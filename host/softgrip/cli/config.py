"""`softgrip config get|set|save|reset`: the board's persistent settings."""
from __future__ import annotations

from .. import protocol as P
from ..errors import SoftgripError
from ..units import parse_quantity, PRESSURE, TIME, FREQUENCY
from ._common import channel_arg, open_device

_UNITS = {"Pa": (PRESSURE, "Pa"), "s": (TIME, "s"), "Hz": (FREQUENCY, "Hz")}


def register(sub) -> None:
    """Adds the `config` command and its actions (get, set, load, dump, save, reset) to the subparsers."""
    p = sub.add_parser("config", help="read and change the board's settings")
    cs = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    g = cs.add_parser("get", help="show one setting, or all of them")
    g.add_argument("name", nargs="?")
    g.add_argument("channel", nargs="?", type=channel_arg)
    g.set_defaults(func=cmd_get)
    s = cs.add_parser("set", help="change a setting in RAM (add --save to keep it)")
    s.add_argument("name")
    s.add_argument("value", help="number, with a unit for pressures, times and rates (e.g. 600kPa, 4ms, 50Hz)")
    s.add_argument("channel", nargs="?", type=channel_arg, help="for per-channel settings: 1..n or all")
    s.add_argument("--save", action="store_true", help="also write the settings to EEPROM")
    s.set_defaults(func=cmd_set)
    lo = cs.add_parser("load", help="apply a settings TOML file (e.g. a rig preset); add --save to keep it")
    lo.add_argument("file")
    lo.add_argument("--save", action="store_true")
    lo.set_defaults(func=cmd_load)
    du = cs.add_parser("dump", help="write every setting of the board into a TOML file")
    du.add_argument("file")
    du.set_defaults(func=cmd_dump)
    cs.add_parser("save", help="write the settings to EEPROM").set_defaults(func=cmd_save)
    cs.add_parser("reset", help="load the defaults (add --save to keep them)").set_defaults(func=cmd_reset)
    cs.choices["reset"].add_argument("--save", action="store_true")


def _spec(name: str):
    spec = P.SETTINGS.get(name)
    if spec is None:
        raise SoftgripError(f"unknown setting {name!r}; known: {', '.join(P.SETTINGS)}")
    return spec


def parse_value(spec, text: str) -> float:
    """Reads a value given at the command line into the setting's SI unit: a pressure, time or frequency may carry a
    unit (50kPa, 20ms), a bare number is in the SI unit.
    """
    if spec.unit in _UNITS:
        table, unit = _UNITS[spec.unit]
        return parse_quantity(text, table, unit, spec.name)
    try:
        return float(text)
    except ValueError:
        raise SoftgripError(f"{spec.name} takes a number ({spec.unit}), not {text!r}") from None


def cmd_get(args) -> int:
    """`config get`: shows one setting or all of them, in SI units; args: the parsed command line; returns the exit
    status.
    """
    name = getattr(args, "name", None)
    with open_device(args) as dev:
        if name:
            spec = _spec(name)
            chans = [getattr(args, "channel", None)] if not spec.per_channel or args.channel not in (None, "all") \
                else list(range(1, dev.channels + 1))
            for ch in chans:
                label = f"{name}[{ch}]" if spec.per_channel else name
                print(f"{label} = {dev.get_setting(name, ch):g} {spec.unit}")
            return 0
        for n, value in dev.settings().items():
            spec = P.SETTINGS[n]
            shown = ", ".join(f"{v:g}" for v in value) if isinstance(value, list) else f"{value:g}"
            print(f"{n:<14} {shown} {spec.unit}    # {spec.doc}")
    return 0


def cmd_set(args) -> int:
    """`config set`: changes a setting (add --save to keep it); args: the parsed command line; returns the exit status.
    """
    spec = _spec(args.name)
    value = parse_value(spec, args.value)
    with open_device(args) as dev:
        chans = [None] if not spec.per_channel else (
            list(range(1, dev.channels + 1)) if args.channel in (None, "all") else [args.channel])
        if spec.per_channel and args.channel is None:
            raise SoftgripError(f"{spec.name} is set per channel: give a channel 1..{dev.channels} or all")
        for ch in chans:
            dev.set_setting(spec.name, value, ch)
        if args.save:
            dev.save_settings()
    print(f"{spec.name} = {value:g} {spec.unit}" + (" (saved)" if args.save else " (not saved; `softgrip config save`)"))
    return 0


def cmd_load(args) -> int:
    """`config load`: applies a settings file; args: the parsed command line; returns the exit status."""
    from ..settings_file import apply_settings, read_settings
    values = read_settings(args.file)
    with open_device(args) as dev:
        apply_settings(dev, values)
        if args.save:
            dev.save_settings()
    print(f"applied {len(values)} settings from {args.file}" + (" (saved)" if args.save else " (not saved)"))
    return 0


def cmd_dump(args) -> int:
    """`config dump`: writes every setting into a file; args: the parsed command line; returns the exit status."""
    from ..settings_file import write_settings
    with open_device(args) as dev:
        write_settings(args.file, dev.settings())
    print(f"wrote {args.file}")
    return 0


def cmd_save(args) -> int:
    """`config save`: writes the settings to EEPROM; args: the parsed command line; returns the exit status."""
    with open_device(args) as dev:
        dev.save_settings()
    print("settings saved to EEPROM")
    return 0


def cmd_reset(args) -> int:
    """`config reset`: loads the defaults; args: the parsed command line; returns the exit status."""
    with open_device(args) as dev:
        dev.reset_settings()
        if args.save:
            dev.save_settings()
    print("defaults loaded" + (" and saved" if args.save else " (not saved)"))
    return 0
