"""All plant parameters in one documented config: dataclasses, SI units, TOML load/dump.

Source of each default: [paper] the seed paper, [datasheet] the named part's datasheet,
[estimate] an engineering estimate (labelled so; replace it with a measurement of your rig).
"""
from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import asdict, dataclass, field, fields, is_dataclass
from pathlib import Path

from ..material.laws import law_from_dict, law_to_dict, paper_silicone
from .geometry import FingerGeometry
from .mechanics import Calibration

P_ATM = 101325.0        # Pa, standard atmosphere
RHO_ANR = 1.185         # kg/m^3, ISO 8778 standard reference atmosphere (20 C, 100 kPa, 65 % RH)
R_AIR = 287.05          # J/(kg K)
GAMMA_AIR = 1.4         # ratio of specific heats of dry air
SUPPLY_KINDS = ("pump", "regulated")
CHAMBER_LAWS = ("barotropic", "energy")
# Sections whose numeric fields may be a list, one value per channel (channel 1 first), as a lab has them.
PER_CHANNEL_SECTIONS = ("valve", "exhaust_valve", "tube", "chamber", "sensor")
PER_CHANNEL_GLOBAL = {"sensor": ("vcc", "v_min", "v_max_margin", "supply_sensor", "time_constant")}


@dataclass
class PumpConfig:
    """The DC diaphragm pump: free flow (m^3/s ANR), dead-head pressure (Pa gauge), supply-node volume (m^3), voltage
    (V), spin-up lag (s).
    """
    free_flow: float = 3.0e-3 / 60.0   # m^3/s (ANR) at zero back pressure, 3 L/min [estimate: DC mini diaphragm pump]
    max_pressure: float = 600e3        # Pa gauge, dead-head pressure [estimate; the firmware's supply_off is 550 kPa]
    supply_volume: float = 20e-6       # m^3, supply node: pump head (or regulator outlet) + manifold + tubing to the valves [estimate]
    nominal_voltage: float = 12.0      # V, pump supply [estimate]
    spinup_time: float = 0.0           # s, first-order lag of the pump's flow after a change of duty (0 = instant;
                                       # tens of ms for a DC mini diaphragm pump [estimate])


@dataclass
class SupplyConfig:
    # "pump": the DC pump of [pump] feeds the supply node; "regulated": a pressure regulator on a shop line or
    # a compressor (an SMC ITV-type electro-pneumatic regulator or a manual one) holds it, the pump command unused.
    """What feeds the supply node: the pump, or a regulator with set pressure (Pa gauge), flow limit (m^3/s ANR), droop
    (Pa per m^3/s ANR) and lag (s).
    """
    kind: str = "pump"
    set_pressure: float = 600e3        # Pa gauge, the regulator's set pressure [estimate: 0.6 MPa shop line]
    flow_limit: float = 0.0            # m^3/s (ANR), most flow the regulator delivers or relieves (0 = unlimited)
    droop: float = 0.0                 # Pa per m^3/s (ANR): output pressure falls by droop x flow drawn
    response_time: float = 0.0         # s, first-order lag of the supply pressure toward set - droop x flow (0 = instant;
                                       # the droop adds droop x the supply node's capacitance to it)


@dataclass
class ValveConfig:
    """The supply valve of each channel: kind, ISO 6358 conductances (m^3/(s Pa)) and critical ratios, response delays
    (s).
    """
    kind: str = "3/2"                  # "3/2" (vents when off; SMC VQ110U) or "2/2" (closed when off; exhaust valve vents)
    conductance: float = 0.18e-3 / 1e5  # m^3/(s Pa), C for P->A: 0.18 dm^3/(s bar) [estimate for the VQ100 class]
    critical_ratio: float = 0.20       # b for P->A [estimate]
    exhaust_conductance: float = 0.18e-3 / 1e5  # C for A->R of the 3/2 valve [estimate]
    exhaust_critical_ratio: float = 0.20
    delay_on: float = 3.5e-3           # s, coil energised -> open [datasheet VQ110U response time]
    delay_off: float = 2.0e-3          # s, coil released -> closed [datasheet VQ110U]


@dataclass
class ExhaustValveConfig:
    """The optional 2/2 exhaust valve of each channel: conductance (m^3/(s Pa)), critical ratio, delays (s)."""
    conductance: float = 0.18e-3 / 1e5  # optional 2/2 exhaust valve (rigs with 2/2 pairs) [estimate]
    critical_ratio: float = 0.20
    delay_on: float = 3.5e-3
    delay_off: float = 2.0e-3


@dataclass
class TubeConfig:
    """The tube from valve to finger: length (m), inner diameter (m), Darcy friction factor."""
    length: float = 0.5                # m, valve to finger [estimate]
    inner_diameter: float = 2.5e-3     # m, 4 mm OD polyurethane tube [estimate]
    friction_factor: float = 0.03      # Darcy friction factor for the tube's effective area [estimate]

    @property
    def volume(self) -> float:
        """Inner volume of the tube, m^3."""
        return math.pi / 4.0 * self.inner_diameter ** 2 * self.length

    @property
    def conductance(self) -> float:
        """Sonic conductance (m^3/(s Pa)) of the tube: effective area A / sqrt(1 + f L / D), S[mm^2] = 5 C[dm^3/(s
        bar)].
        """
        area = math.pi / 4.0 * self.inner_diameter ** 2
        s_eff = area / math.sqrt(1.0 + self.friction_factor * self.length / self.inner_diameter)
        return (s_eff * 1e6 / 5.0) * 1e-3 / 1e5


@dataclass
class ChamberConfig:
    # "barotropic": p = p_atm (rho/rho_atm)^k; "energy": the chamber gas's energy equation (inflow enthalpy at
    # the wall temperature, outflow at the gas's, p dV work, heat transfer to the walls); it tends to the
    # barotropic law with k = 1 as wall_heat_transfer grows and to adiabatic (k = 1.4) for a closed chamber at 0.
    """The finger's air chamber: gas law, heat transfer (W/K), dead volume (m^3), compliance (m^3/Pa) and leaks."""
    law: str = "barotropic"
    wall_heat_transfer: float = 0.15   # W/K, energy law: h A of the airbags and tube [estimate: h ~ 20 W/(m^2 K)
                                       # over ~7e-3 m^2 -> thermal time constant ~40 ms at rest]
    polytropic_index: float = 1.2      # p ~ rho^k during filling/venting [estimate, between isothermal 1 and adiabatic 1.4]
    # Thermal relaxation (neutral by default): a quick change of the air's density moves the pressure along
    # fast_index (the air heats or cools, ~1.4 adiabatic); the difference relaxes to the law above at
    # thermal_rate (1/s, 1 / thermal time constant against the walls).
    fast_index: float = 0.0            # 0 = polytropic_index
    thermal_rate: float = 0.0
    dead_volume: float = 0.5e-6        # m^3, airflow passage, fittings and finger inlet [estimate]
    wall_compliance: float = 2.0e-12   # m^3/Pa, airbag ballooning beyond the bending wedge [estimate]
    leak_conductance: float = 0.0      # m^3/(s Pa), C of a leak to atmosphere (0 = tight)
    leak_critical_ratio: float = 0.5
    laminar_leak: float = 0.0          # m^3 (ANR)/(s Pa), a porous or capillary leak: flow ~ gauge pressure


@dataclass
class SensorConfig:
    """The ratiometric pressure sensor: supply (V), offset and gain (fraction of Vs, per Pa gauge), noise (V rms), lag
    (s), rails (V).
    """
    vcc: float = 5.0                   # V, sensor supply [datasheet MPX5700GP: 5.0 V typ]
    offset: float = 0.04               # fraction of Vs at 0 kPa [datasheet MPX5700GP transfer function]
    gain: float = 0.0012858e-3         # fraction of Vs per Pa [datasheet: 0.0012858 per kPa]
    noise: float = 0.003               # V rms output noise [estimate]
    time_constant: float = 1.0e-3      # s, first-order lag [datasheet MPX5700GP response time 1 ms]
    v_min: float = 0.0                 # V, output rails
    v_max_margin: float = 0.1          # V, output cannot exceed vcc - margin [estimate]
    supply_sensor: bool = False        # a supply-pressure sensor is fitted (board A4)


@dataclass
class MechanicsConfig:
    """The finger's mechanics: silicone density (kg/m^3), damping ratio, calibration factors, angle table range (Pa
    gauge).
    """
    density: float = 1100.0            # kg/m^3 silicone rubber [estimate]
    damping_ratio: float = 0.5         # first bending mode [estimate]
    k_section: float = Calibration.k_section     # fitted on seed Tables 1, 2, 4, 5
    k_wall: float = Calibration.k_wall           # fitted
    k_membrane: float = Calibration.k_membrane   # fitted
    k_face: float = Calibration.k_face           # fitted
    table_pressure: float = 700e3      # Pa, the quasi-static angle is tabulated up to this (sensor full scale)

    @property
    def calibration(self) -> Calibration:
        """The calibration factors as a Calibration (k_contact at its default)."""
        return Calibration(self.k_section, self.k_wall, self.k_membrane, self.k_face)


@dataclass
class PlantConfig:
    """Every plant parameter of a rig, SI units (Pa, s, m, kg, K); per-channel sections may hold lists."""
    channels: int = 4                  # one finger per channel [paper: four-channel rig]
    p_atm: float = P_ATM
    temperature: float = 293.15        # K
    max_substep: float = 0.5e-3        # s, longest explicit integration sub-step (stable: see docs/plant.md)
    seed: int = 0                      # sensor-noise RNG seed
    finger: FingerGeometry = field(default_factory=FingerGeometry)   # [paper 2.3 final design]
    material: dict = field(default_factory=lambda: law_to_dict(paper_silicone()))  # [paper: Neo-Hookean C10]
    mechanics: MechanicsConfig = field(default_factory=MechanicsConfig)
    pump: PumpConfig = field(default_factory=PumpConfig)
    supply: SupplyConfig = field(default_factory=SupplyConfig)
    valve: ValveConfig = field(default_factory=ValveConfig)
    exhaust_valve: ExhaustValveConfig = field(default_factory=ExhaustValveConfig)
    tube: TubeConfig = field(default_factory=TubeConfig)
    chamber: ChamberConfig = field(default_factory=ChamberConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)

    def law(self):
        """The silicone's hyperelastic law (softgrip.material.laws) built from the material table."""
        return law_from_dict(self.material)

    def validate(self) -> "PlantConfig":
        """Checks the values a user can get wrong; raises ValueError with one line; returns self."""
        if not 1 <= int(self.channels) <= 8:
            raise ValueError(f"channels must be 1..8, got {self.channels}")
        if self.valve.kind not in ("3/2", "2/2"):
            raise ValueError(f"valve.kind must be '3/2' or '2/2', got {self.valve.kind!r}")
        if self.supply.kind not in SUPPLY_KINDS:
            raise ValueError(f"supply.kind must be 'pump' or 'regulated', got {self.supply.kind!r}")
        if self.max_substep <= 0:
            raise ValueError("max_substep must be positive")
        for section, name in (("supply", "flow_limit"), ("supply", "droop"), ("supply", "response_time"),
                              ("pump", "spinup_time")):
            if getattr(getattr(self, section), name) < 0:
                raise ValueError(f"{section}.{name} must not be negative")
        if self.supply.kind == "regulated" and not 0 < self.supply.set_pressure < 2e6:
            raise ValueError(f"supply.set_pressure must be within 0..2 MPa gauge, got {self.supply.set_pressure:g} Pa")
        self._check_per_channel()
        for c in range(int(self.channels)):
            ch = self.for_channel(c).chamber
            if ch.law not in CHAMBER_LAWS:
                raise ValueError(f"chamber.law must be 'barotropic' or 'energy', got {ch.law!r}")
            if ch.wall_heat_transfer < 0:
                raise ValueError("chamber.wall_heat_transfer must not be negative")
            if ch.law == "energy" and (ch.fast_index or ch.thermal_rate):
                raise ValueError("chamber.fast_index and thermal_rate belong to law = 'barotropic'; the energy "
                                 "law has its own heat transfer (wall_heat_transfer)")
        self.law()
        self.finger.check()
        return self

    # Lists (one value per channel) only where PER_CHANNEL_SECTIONS allows them, each as long as `channels`.
    def _check_per_channel(self) -> None:
        for sec in fields(self):
            value = getattr(self, sec.name)
            if not is_dataclass(value):
                continue
            for f in fields(value):
                v = getattr(value, f.name)
                if not isinstance(v, list):
                    continue
                if sec.name not in PER_CHANNEL_SECTIONS or f.name in PER_CHANNEL_GLOBAL.get(sec.name, ()):
                    raise ValueError(f"{sec.name}.{f.name} is one value for the rig, not a list per channel")
                if len(v) != int(self.channels):
                    raise ValueError(f"{sec.name}.{f.name} has {len(v)} values for {self.channels} channels")

    def for_channel(self, c: int) -> "PlantConfig":
        """The config as channel c (0-based) sees it: every per-channel list replaced by its c-th value."""
        out = copy.deepcopy(self)
        for name in PER_CHANNEL_SECTIONS:
            sec = getattr(out, name)
            for f in fields(sec):
                v = getattr(sec, f.name)
                if isinstance(v, list):
                    setattr(sec, f.name, v[c])
        return out

    def to_dict(self) -> dict:
        """The config as a nested dict of plain values (SI units)."""
        return _to_plain(self)

    @classmethod
    def from_dict(cls, d: dict) -> "PlantConfig":
        """A validated config from a nested dict (SI units); unknown keys or wrong types raise ValueError."""
        return _from_plain(cls, d, "").validate()

    @classmethod
    def load(cls, path) -> "PlantConfig":
        """A validated config read from a TOML file (SI units)."""
        with open(path, "rb") as f:
            return cls.from_dict(tomllib.load(f))

    def dump(self, path) -> None:
        """Writes the config to a TOML file (SI units)."""
        Path(path).write_text(dumps_toml(self.to_dict()))


# Plausible ranges (SI) of the values a user writes for a rig: a value outside is most likely in the wrong unit.
# section.key -> (low, high, SI unit).
PLAUSIBLE = {
    "channels": (1, 8, ""),
    "p_atm": (5e4, 1.2e5, "Pa"),
    "temperature": (250.0, 350.0, "K"),
    "pump.free_flow": (1e-7, 1e-2, "m^3/s ANR"),
    "pump.max_pressure": (1e4, 1.5e6, "Pa"),
    "pump.supply_volume": (1e-7, 1e-2, "m^3"),
    "pump.spinup_time": (0.0, 2.0, "s"),
    "supply.set_pressure": (1e3, 1.0e6, "Pa"),
    "supply.flow_limit": (0.0, 0.1, "m^3/s ANR"),
    "supply.droop": (0.0, 1e11, "Pa per m^3/s ANR"),
    "supply.response_time": (0.0, 10.0, "s"),
    "valve.conductance": (1e-11, 1e-6, "m^3/(s Pa)"),
    "valve.critical_ratio": (0.0, 0.99, ""),
    "valve.exhaust_conductance": (0.0, 1e-6, "m^3/(s Pa)"),
    "valve.exhaust_critical_ratio": (0.0, 0.99, ""),
    "valve.delay_on": (0.0, 0.1, "s"),
    "valve.delay_off": (0.0, 0.1, "s"),
    "exhaust_valve.conductance": (0.0, 1e-6, "m^3/(s Pa)"),
    "exhaust_valve.critical_ratio": (0.0, 0.99, ""),
    "exhaust_valve.delay_on": (0.0, 0.1, "s"),
    "exhaust_valve.delay_off": (0.0, 0.1, "s"),
    "tube.length": (0.0, 20.0, "m"),
    "tube.inner_diameter": (1e-4, 0.02, "m"),
    "tube.friction_factor": (0.0, 0.2, ""),
    "chamber.polytropic_index": (1.0, 1.4, ""),
    "chamber.wall_heat_transfer": (0.0, 100.0, "W/K"),
    "chamber.dead_volume": (0.0, 1e-3, "m^3"),
    "chamber.wall_compliance": (0.0, 1e-9, "m^3/Pa"),
    "chamber.leak_conductance": (0.0, 1e-7, "m^3/(s Pa)"),
    "sensor.vcc": (2.5, 12.0, "V"),
    "sensor.offset": (0.0, 0.5, "fraction of Vs"),
    "sensor.gain": (1e-9, 1e-4, "fraction of Vs per Pa"),
    "sensor.noise": (0.0, 0.1, "V"),
    "sensor.time_constant": (0.0, 0.5, "s"),
}


def implausible(cfg: "PlantConfig") -> list[str]:
    """One line per value of cfg outside PLAUSIBLE (each value of a per-channel list is checked)."""
    out = []
    for key, (lo, hi, unit) in PLAUSIBLE.items():
        obj = cfg
        for part in key.split("."):
            obj = getattr(obj, part)
        for i, v in enumerate(obj if isinstance(obj, list) else [obj]):
            if not lo <= v <= hi:
                where = f"{key}[{i + 1}]" if isinstance(obj, list) else key
                out.append(f"{where} = {v:g} is outside {lo:g}..{hi:g}{' ' + unit if unit else ''} "
                           "(values are SI: m, Pa, s, m^3/s)")
    return out


# Dataclass -> nested dict of plain values.
def _to_plain(obj):
    if is_dataclass(obj):
        return {f.name: _to_plain(getattr(obj, f.name)) for f in fields(obj)}
    if isinstance(obj, dict):
        return {k: _to_plain(v) for k, v in obj.items()}
    return obj


# Nested dict -> dataclass; unknown keys and wrong types raise ValueError naming the TOML key (where = "tube").
def _from_plain(cls, d, where):
    if not isinstance(d, dict):
        raise ValueError(f"expected a table [{where}]" if where else "expected a table")
    known = {f.name: f for f in fields(cls)}
    unknown = set(d) - set(known)
    if unknown:
        raise ValueError(f"unknown key(s) in {'[' + where + ']' if where else 'the top level'}: "
                         f"{', '.join(sorted(unknown))}")
    kwargs = {}
    defaults = cls()
    for name, value in d.items():
        current = getattr(defaults, name)
        if is_dataclass(current):
            kwargs[name] = _from_plain(type(current), value, f"{where}.{name}" if where else name)
        elif isinstance(value, list) and isinstance(current, (int, float, str)) and not isinstance(current, bool):
            kwargs[name] = [_plain_value(where, name, current, v) for v in value]   # one per channel
        else:
            kwargs[name] = _plain_value(where, name, current, value)
    return cls(**kwargs)


# One value converted to the type of the field's default; ValueError naming the field otherwise.
def _plain_value(where, name, current, value):
    try:
        if isinstance(current, bool):
            if value in (0, 1) and not isinstance(value, float):
                return bool(value)
            raise TypeError
        if isinstance(current, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            if isinstance(value, bool) or not isinstance(value, int):
                raise TypeError
            return value
        if isinstance(current, float):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError
            return float(value)
        if isinstance(current, str) and not isinstance(value, str):
            raise TypeError
    except TypeError:
        kind = {"float": "a number (SI units)", "int": "an integer", "bool": "true or false", "str": "a string"}
        raise ValueError(f"{where + '.' if where else ''}{name} must be {kind.get(type(current).__name__, type(current).__name__)}, "
                         f"got {value!r}") from None
    return value


def dumps_toml(d: dict, prefix: str = "") -> str:
    """Minimal TOML writer for nested dicts of numbers, strings, bools and lists; prefix is the enclosing table's name.
    """
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    out = ""
    if lines:
        out += ("" if not prefix else f"[{prefix}]\n") + "\n".join(lines) + "\n\n"
    for k, v in tables:
        out += dumps_toml(v, f"{prefix}.{k}" if prefix else k)
    return out


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ValueError(f"cannot write {v!r} to TOML")
