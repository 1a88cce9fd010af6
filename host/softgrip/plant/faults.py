"""Built-in faults, each an effect (see effects.py). Channels are 1-based as on the board's labels;
channel=None means every channel (or the shared supply for pump_failure and supply_sag).

    sensor_open(channel)                    sensor output floats low: 0 V plus noise
    sensor_short(channel, to="vcc"|"gnd")   sensor output tied to the supply rail (default) or ground
    leak(channel, conductance=2e-10)        extra orifice to atmosphere, C in m^3/(s Pa) (0.002 dm^3/(s bar))
    blocked_tube(channel, fraction=0.0)     tube conductance scaled by fraction (0 = fully blocked)
    pump_failure(fraction=0.0)              pump flow scaled by fraction (0 = dead pump)
    valve_stuck_open(channel)               supply valve passes P->A whatever the coil does
    valve_stuck_shut(channel)               supply valve never opens (a 3/2 valve stays venting)
    supply_sag(vcc=4.5, pump=None)          sensor supply falls to vcc volts; pump flow scales by pump
                                            (default vcc / nominal: the same rail feeds both)
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

FAULT_NAMES = ("sensor_open", "sensor_short", "leak", "blocked_tube", "pump_failure", "valve_stuck_open",
               "valve_stuck_shut", "supply_sag")
_CHANNEL_FAULTS = {"sensor_open", "sensor_short", "leak", "blocked_tube", "valve_stuck_open", "valve_stuck_shut"}
_PARAMS = {"sensor_open": set(), "sensor_short": {"to"}, "leak": {"conductance"}, "blocked_tube": {"fraction"},
           "pump_failure": {"fraction"}, "valve_stuck_open": set(), "valve_stuck_shut": set(),
           "supply_sag": {"vcc", "pump"}}


@dataclass
class Fault:
    """One built-in fault (see the module docstring): its name, the 0-based channels it applies to, its parameters."""
    name: str
    channels: tuple          # 0-based channel indices it applies to
    params: dict = field(default_factory=dict)

    def configure(self, plant, channel_configs):
        """Per-channel config edits (leak, blocked tube, stuck valve) and the shared pump and sensor-supply factors."""
        for c in self.channels:
            cfg = channel_configs[c]
            if self.name == "leak":
                cfg.chamber.leak_conductance += float(self.params.get("conductance", 2e-10))
            elif self.name == "blocked_tube":
                plant._tube_factor[c] = float(self.params.get("fraction", 0.0))
            elif self.name == "valve_stuck_open":
                plant._stuck[c] = 1.0
            elif self.name == "valve_stuck_shut":
                plant._stuck[c] = 0.0
        if self.name == "pump_failure":
            plant._pump_factor *= float(self.params.get("fraction", 0.0))
        elif self.name == "supply_sag":
            vcc = float(self.params.get("vcc", 4.5))
            plant._vcc_factor = vcc / plant.config.sensor.vcc
            plant._pump_factor *= float(self.params.get("pump", vcc / plant.config.sensor.vcc))


@dataclass
class SensorFault(Fault):
    """A fault of the sensors (sensor_open, sensor_short): it acts on the plant's outputs, the others only configure
    the plant (so a plant with only those is stepped and read by its C kernel alone)."""

    def output(self, plant, out):
        """Sensor faults act on the output: an open sensor reads noise near 0 V, a shorted one its rail (V)."""
        if self.name == "sensor_open":
            for c in self.channels:
                out.sensor_volts[c] = abs(plant._rng.normal(0.0, max(plant.config.sensor.noise, 1e-4)))
        elif self.name == "sensor_short":
            rail = 0.0 if self.params.get("to", "vcc") == "gnd" else out.vcc
            for c in self.channels:
                out.sensor_volts[c] = rail
        return out


def make_fault(name: str, channel, n_channels: int, params: dict) -> Fault:
    """Builds a Fault from inject_fault's arguments (channel 1-based, None = all); raises ValueError for unknown names,
    channels or parameters.
    """
    if name not in FAULT_NAMES:
        raise ValueError(f"unknown fault {name!r}; choose one of {', '.join(FAULT_NAMES)}")
    unknown = set(params) - _PARAMS[name]
    if unknown:
        raise ValueError(f"fault {name} takes no parameter(s) {', '.join(sorted(unknown))}")
    if name == "sensor_short" and params.get("to", "vcc") not in ("vcc", "gnd"):
        raise ValueError("sensor_short: to must be 'vcc' or 'gnd'")
    if channel is None or name not in _CHANNEL_FAULTS:
        channels = tuple(range(n_channels))
    else:
        chs = np.atleast_1d(channel).tolist()
        for ch in chs:
            if not 1 <= int(ch) <= n_channels:
                raise ValueError(f"channel {ch} out of range 1..{n_channels}")
        channels = tuple(int(ch) - 1 for ch in chs)
    return (SensorFault if name in ("sensor_open", "sensor_short") else Fault)(name, channels, dict(params))
