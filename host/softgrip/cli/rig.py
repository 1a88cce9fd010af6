"""`softgrip rig new FILE`: a commented plant config (PlantConfig TOML) for the user's parts; `softgrip rig check
FILE`: validates one (unknown keys, types, implausible values in the wrong unit), one line per problem."""
from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

from ..errors import SoftgripError
from ..units import parse_duration, parse_length, parse_pressure

FLOW = {"m3/s": 1.0, "l/s": 1e-3, "l/min": 1e-3 / 60.0, "lpm": 1e-3 / 60.0, "ml/s": 1e-6, "ml/min": 1e-6 / 60.0}
VALVE_C = {"dm3/(s*bar)": 1e-3 / 1e5, "dm3/(s bar)": 1e-3 / 1e5, "l/(s*bar)": 1e-3 / 1e5, "m3/(s*pa)": 1.0}
# Analog pressure sensors on the board's 5 V ADC: output = Vs (offset + gain * p) [datasheets].
SENSORS = {
    "mpx5700": (0.04, 0.0012858e-3, "NXP MPX5700GP/AP, 0-700 kPa"),
    "mpx5500": (0.04, 0.0018e-3, "NXP MPX5500DP, 0-500 kPa"),
    "mpx5100": (0.04, 0.009e-3, "NXP MPX5100GP/DP, 0-100 kPa"),
}


def register(subparsers) -> None:
    """Adds `softgrip rig new` and `softgrip rig check` to the subparsers."""
    rig = subparsers.add_parser("rig", help="write or check a plant config (TOML) describing your rig's parts")
    sub = rig.add_subparsers(dest="rig_command", metavar="ACTION")
    rig.set_defaults(func=lambda args: _help(rig))
    new = sub.add_parser("new", help="write a commented plant config for your parts",
                         description="Writes a PlantConfig TOML (SI units, every value commented with its unit and "
                                     "source) for a pump or regulated supply, 3/2 valves or 2/2 pairs, tubes and "
                                     "sensors. Values accept units: 0.6MPa, 60L/min, 4ms, 500mm. A list "
                                     "'0.5m,0.8m,0.5m,0.5m' gives one value per channel.")
    new.add_argument("file", metavar="FILE.toml")
    new.add_argument("--channels", type=int, default=4, help="fingers/channels (default 4)")
    new.add_argument("--supply", choices=["pump", "regulated"], default="pump",
                     help="a DC pump (default) or a pressure regulator on a shop line / an SMC ITV-type regulator")
    new.add_argument("--pump-flow", default="3L/min", help="pump free flow (default 3L/min)")
    new.add_argument("--pump-pressure", default="600kPa", help="pump dead-head pressure (default 600kPa)")
    new.add_argument("--pump-spinup", default="0ms", help="pump motor spin-up time constant (default 0)")
    new.add_argument("--set-pressure", default="0.6MPa", help="regulator set pressure (default 0.6MPa)")
    new.add_argument("--flow-limit", default="0", help="regulator's most flow, e.g. 60L/min (default 0 = unlimited)")
    new.add_argument("--droop", default="0", metavar="DROP@FLOW",
                     help="regulator droop as a pressure drop at a flow, e.g. 10kPa@60L/min (default 0)")
    new.add_argument("--response-time", default="0ms", help="regulator first-order response time (default 0)")
    new.add_argument("--valve", choices=["3/2", "2/2"], default="3/2",
                     help="3/2 valves (vent when off; default) or 2/2 pairs (supply + exhaust valve per finger)")
    new.add_argument("--valve-c", default="0.18", help="valve sonic conductance C, dm3/(s*bar) (default 0.18)")
    new.add_argument("--valve-b", default="0.2", help="valve critical pressure ratio b (default 0.2)")
    new.add_argument("--valve-delay-on", default="3.5ms", help="valve opening delay (default 3.5ms)")
    new.add_argument("--valve-delay-off", default="2ms", help="valve closing delay (default 2ms)")
    new.add_argument("--tube-length", default="0.5m", help="tube valve -> finger (default 0.5m)")
    new.add_argument("--tube-id", default="2.5mm", help="tube inner diameter (default 2.5mm)")
    new.add_argument("--sensor", choices=sorted(SENSORS), default="mpx5700", help="pressure sensor (default mpx5700)")
    new.add_argument("--supply-sensor", action="store_true", help="a supply-pressure sensor is fitted (board A4)")
    new.add_argument("--chamber-law", choices=["barotropic", "energy"], default="barotropic",
                     help="chamber gas law (default barotropic; energy: with heat transfer to the walls)")
    new.set_defaults(func=run_new)
    check = sub.add_parser("check", help="validate a plant config TOML: one line per problem, exit 1 if any")
    check.add_argument("file", metavar="FILE.toml")
    check.set_defaults(func=run_check)


# Prints the rig command's help.
def _help(parser) -> int:
    parser.print_help()
    return 2


def parse_flow(text: str) -> float:
    """A flow in m^3/s (ANR) from text such as "60L/min", "1e-3 m3/s" (a bare number is m^3/s)."""
    m = re.match(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S*)\s*$", str(text))
    if not m:
        raise SoftgripError(f"cannot read flow {text!r}: expected a number with a unit, e.g. 60L/min")
    unit = m.group(2).lower() or "m3/s"
    if unit not in FLOW:
        raise SoftgripError(f"unknown flow unit {m.group(2)!r} in {text!r}; use one of: {', '.join(FLOW)}")
    return float(m.group(1)) * FLOW[unit]


# A valve conductance C in m^3/(s Pa) from "0.18" (dm^3/(s bar)) or "0.18 dm3/(s*bar)".
def _conductance(text: str) -> float:
    m = re.match(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$", str(text))
    unit = (m.group(2).lower() if m else "") or "dm3/(s*bar)"
    if not m or unit not in VALVE_C:
        raise SoftgripError(f"cannot read valve conductance {text!r}: give C in dm3/(s*bar), e.g. 0.18")
    return float(m.group(1)) * VALVE_C[unit]


# One value or a comma-separated list (one per channel) through parse.
def _per_channel(text: str, parse, channels: int, what: str):
    parts = [x for x in str(text).split(",") if x.strip()]
    if len(parts) == 1:
        return parse(parts[0])
    if len(parts) != channels:
        raise SoftgripError(f"{what}: {len(parts)} values for {channels} channels")
    return [parse(x) for x in parts]


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return f"{v:.6g}" if isinstance(v, float) else repr(v)


def rig_toml(args) -> str:
    """The commented TOML text (SI units) of a rig from the parsed options."""
    n = args.channels
    if not 1 <= n <= 8:
        raise SoftgripError(f"--channels must be 1..8, got {n}")
    pressure = lambda t: parse_pressure(t, default_unit=None)   # noqa: E731
    sens_offset, sens_gain, sens_name = SENSORS[args.sensor]
    drop, _, at = str(args.droop).partition("@")
    if at:
        flow_at = parse_flow(at)
        if flow_at <= 0:
            raise SoftgripError(f"--droop {args.droop!r}: the flow after @ must be positive")
        droop = parse_pressure(drop, default_unit=None) / flow_at
    elif float(re.sub(r"[^\d.eE+-]", "", drop) or 0) == 0:
        droop = 0.0
    else:
        raise SoftgripError(f"--droop {args.droop!r}: give a pressure drop at a flow, e.g. 10kPa@60L/min")
    sections = [("", [("channels", n, "fingers, one per channel")])]
    supply = [("kind", args.supply, '"pump" (DC pump, [pump]) or "regulated" (pressure regulator)')]
    regulator = [("set_pressure", pressure(args.set_pressure), "Pa gauge, regulator set pressure"),
                 ("flow_limit", parse_flow(args.flow_limit), "m^3/s ANR, most flow it delivers (0 = unlimited)"),
                 ("droop", droop, "Pa per m^3/s ANR drawn"),
                 ("response_time", parse_duration(args.response_time, None), "s, first-order response")]
    pump_parts = [("free_flow", parse_flow(args.pump_flow), "m^3/s ANR at zero back pressure"),
                  ("max_pressure", pressure(args.pump_pressure), "Pa gauge, dead-head pressure"),
                  ("spinup_time", parse_duration(args.pump_spinup, None), "s, motor spin-up lag (0 = instant)")]
    sections.append(("supply", supply + (regulator if args.supply == "regulated" else [])))
    pump = [("supply_volume", 20e-6, "m^3, volume between the supply and the valves (manifold, tubing) [estimate]")]
    if args.supply == "pump":
        pump = pump_parts + pump
    sections.append(("pump", pump))
    c = lambda t: _per_channel(t, _conductance, n, "--valve-c")   # noqa: E731
    valve = [("kind", args.valve, '"3/2" (vents when off) or "2/2" (a supply + exhaust valve pair)'),
             ("conductance", c(args.valve_c), "m^3/(s Pa), sonic conductance C (1 dm^3/(s bar) = 1e-8)"),
             ("critical_ratio", _per_channel(args.valve_b, float, n, "--valve-b"), "critical pressure ratio b"),
             ("delay_on", parse_duration(args.valve_delay_on, None), "s, energised -> open"),
             ("delay_off", parse_duration(args.valve_delay_off, None), "s, released -> closed")]
    if args.valve == "3/2":
        valve += [("exhaust_conductance", c(args.valve_c), "m^3/(s Pa), C of the A -> R vent path"),
                  ("exhaust_critical_ratio", _per_channel(args.valve_b, float, n, "--valve-b"), "b of the vent path")]
    sections.append(("valve", valve))
    if args.valve == "2/2":
        sections.append(("exhaust_valve", [
            ("conductance", c(args.valve_c), "m^3/(s Pa), C of the 2/2 exhaust valve"),
            ("critical_ratio", _per_channel(args.valve_b, float, n, "--valve-b"), "its critical pressure ratio b"),
            ("delay_on", parse_duration(args.valve_delay_on, None), "s, command open -> open"),
            ("delay_off", parse_duration(args.valve_delay_off, None), "s, command closed -> closed")]))
    length = lambda t: parse_length(t, default_unit=None)   # noqa: E731
    sections.append(("tube", [
        ("length", _per_channel(args.tube_length, length, n, "--tube-length"), "m, valve to finger"),
        ("inner_diameter", _per_channel(args.tube_id, length, n, "--tube-id"), "m")]))
    chamber = [("law", args.chamber_law, '"barotropic" (p ~ rho^k) or "energy" (with heat transfer to the walls)')]
    chamber += ([("wall_heat_transfer", 0.15, "W/K, h A of airbags and tube [estimate]")]
                if args.chamber_law == "energy" else [("polytropic_index", 1.2, "k of p ~ rho^k [estimate]")])
    sections.append(("chamber", chamber))
    sections.append(("sensor", [
        ("offset", sens_offset, f"fraction of Vs at 0 Pa [{sens_name} datasheet]"),
        ("gain", sens_gain, "fraction of Vs per Pa [datasheet]"),
        ("supply_sensor", bool(args.supply_sensor), "a supply-pressure sensor is fitted (board A4)")]))
    lines = ["# softgrip plant config (PlantConfig TOML, SI units) written by `softgrip rig new`.",
             "# Everything not listed is the default rig (docs/plant.md); `softgrip rig check` validates this file.",
             "# A list gives one value per channel, channel 1 first."]
    for name, items in sections:
        lines.append("")
        if name:
            lines.append(f"[{name}]")
        width = max(len(f"{k} = {_fmt(v)}") for k, v, _ in items)
        lines += [f"{k} = {_fmt(v)}".ljust(width) + f"  # {doc}" for k, v, doc in items]
    return "\n".join(lines) + "\n"


def run_new(args) -> int:
    """`rig new`: writes the rig file and checks it; args: the parsed command line; returns the exit status."""
    text = rig_toml(args)
    problems = check_text(text, args.file)
    if problems:
        raise SoftgripError(problems[0])
    try:
        Path(args.file).write_text(text)
    except OSError as exc:
        raise SoftgripError(f"cannot write {args.file}: {exc.strerror}") from None
    print(f"wrote {args.file}", file=sys.stderr)
    return 0


def check_text(text: str, name: str) -> list[str]:
    """Problems of a plant config's TOML text, one line each ("NAME: ..."); empty when it is valid."""
    from ..plant import PlantConfig
    from ..plant.config import implausible
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        return [f"{name}: not valid TOML ({exc})"]
    try:
        cfg = PlantConfig.from_dict(doc)
    except (ValueError, TypeError) as exc:
        return [f"{name}: {str(exc).splitlines()[0]}"]
    return [f"{name}: {p}" for p in implausible(cfg)]


def run_check(args) -> int:
    """`rig check`: validates a rig file: prints each problem on one line and returns 1, or "FILE: ok" and 0."""
    try:
        text = Path(args.file).read_text()
    except OSError as exc:
        raise SoftgripError(f"cannot read {args.file}: {exc.strerror}") from None
    problems = check_text(text, args.file)
    for p in problems:
        print(f"softgrip: error: {p}", file=sys.stderr)
    if not problems:
        print(f"{args.file}: ok")
    return 1 if problems else 0
