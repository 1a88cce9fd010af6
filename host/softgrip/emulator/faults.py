"""Fault injection names and the `--fault` spec syntax: NAME[:CH][,key=value,...], channels numbered from 1."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import SoftgripError

PLANT_FAULTS = ("sensor_open", "sensor_short", "leak", "blocked_tube", "pump_failure",
                "valve_stuck_open", "valve_stuck_shut", "supply_sag")
EMULATOR_FAULTS = ("link_lost",)
FAULTS = PLANT_FAULTS + EMULATOR_FAULTS


@dataclass
class FaultSpec:
    """A parsed --fault spec: the fault's name, its 1-based channel (None = all or not channel-specific), its parameters
    (SI units).
    """
    name: str
    channel: int | None = None                 # 1-based, None = not channel-specific / all
    params: dict = field(default_factory=dict)


def parse_fault(spec: str) -> FaultSpec:
    """Parses a spec NAME[:CH][,key=value,...], e.g. "leak:2,conductance=2e-10" into FaultSpec("leak", 2,
    {"conductance": 2e-10}); values that are not numbers stay strings.
    """
    head, *pairs = spec.split(",")
    name, _, ch = head.partition(":")
    name = name.strip()
    if name not in FAULTS:
        raise SoftgripError(f"unknown fault {name!r}; known: {', '.join(FAULTS)}")
    channel = None
    if ch:
        try:
            channel = int(ch)
        except ValueError:
            raise SoftgripError(f"fault {spec!r}: channel must be a number from 1") from None
        if channel < 1:
            raise SoftgripError(f"fault {spec!r}: channels are numbered from 1")
    params = {}
    for pair in pairs:
        key, eq, value = pair.partition("=")
        if not eq:
            raise SoftgripError(f"fault {spec!r}: expected key=value, got {pair!r}")
        try:
            params[key.strip()] = float(value)
        except ValueError:
            params[key.strip()] = value.strip()      # e.g. sensor_short,to=gnd
    return FaultSpec(name, channel, params)
