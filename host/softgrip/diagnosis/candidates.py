"""The candidate-effect library: each effect is a documented augmentation of the plant with a few
parameters and physical bounds (docs/diagnosis.md, "Candidate library").

Two kinds: `plant` effects change the plant's configuration through softgrip.plant's parameter overrides
(softgrip.plant.Override per channel, or a global config edit) and need a new replay; `output` effects act
on the replayed signals (sensor and finger-mechanics effects that do not feed back on the pneumatics)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from ..plant import PlantConfig


@dataclass(frozen=True)
class Param:
    """One parameter of a candidate effect: name, unit, bounds, neutral value (the effect absent), scope, meaning and
    typical deviation (its unit).
    """
    name: str
    unit: str
    lo: float
    hi: float
    neutral: float                 # the value at which the effect is absent
    scope: str = "channel"         # "channel": one value per active channel; "global": one value
    doc: str = ""
    scale: float = 0.0             # typical size of a real deviation (fit step scale); 0: a quarter of the range


@dataclass
class Candidate:
    """One candidate effect of the library: its subsystem, kind (plant or output), parameters, the signals it can change
    and how it is applied.
    """
    name: str
    subsystem: str                 # sensor, valve, tubing, chamber, finger mechanics, pump
    kind: str                      # "plant" or "output"
    params: tuple
    signals: tuple                 # which measured signals it can change: pressure, angle, supply
    doc: str
    edits: object = None           # plant kind: (values, config) -> (global_edits, channel_edits)
    apply: object = None           # (signals, values, context) -> None, edits the replayed signals in place
                                   # (output kind; a plant effect may have one too)
    stage: str = "sample"          # when apply runs: "tick" (before sampling) or "sample"
    starts: tuple = ()             # extra start points {param: value} (every channel) tried before the fit
    retime: bool = False           # shifts the timing of the response: the PWM phase is refitted with it
    min_channels: int = 1          # active channels it needs to be told apart from nothing


# ---- plant effects -------------------------------------------------------------------------------------

def _valve_timing(v, cfg):
    return {}, {"valve.delay_on": v["delay_on"], "valve.delay_off": v["delay_off"]}


def _valve_flow(v, cfg):
    return {}, {"valve.conductance": cfg.valve.conductance * v["supply_factor"],
                "valve.critical_ratio": v["supply_b"],
                "valve.exhaust_conductance": cfg.valve.exhaust_conductance * v["exhaust_factor"]}


def _supply_coupling(v, cfg):
    return {"pump.supply_volume": cfg.pump.supply_volume * v["volume_factor"]}, {}


def _tube(v, cfg):
    return {}, {"tube.length": v["length"], "tube.inner_diameter": v["inner_diameter"]}


def _leak(v, cfg):
    return {}, {"chamber.leak_conductance": v["conductance"], "chamber.laminar_leak": v["laminar"]}


def _pump(v, cfg):
    return {"pump.free_flow": cfg.pump.free_flow * v["flow_factor"], "pump.max_pressure": v["max_pressure"]}, {}


def _polytropic(v, cfg):
    return {}, {"chamber.polytropic_index": v["index"], "chamber.fast_index": v["fast_index"],
                "chamber.thermal_rate": v["thermal_rate"]}


# ---- output effects ------------------------------------------------------------------------------------

def _offset_gain(sig, v, ctx):
    sig["pressure"] = sig["pressure"] * v["gain"] + v["offset"]


def _supply_sag(sig, v, ctx):
    # ratiometric sensor on a rail that sags by `sag` while the pump runs; the ADC reference does not
    k = 1.0 - v["sag"] * ctx["pump"][:, None]
    p0 = ctx["p_zero"]
    sig["pressure"] = (sig["pressure"] + p0) * k - p0
    if sig.get("supply") is not None:
        sig["supply"] = (sig["supply"] + p0) * k[:, 0] - p0


def _sensor_lag(sig, v, ctx):
    out = sig["pressure"].copy()
    for c, tau in enumerate(np.atleast_1d(v["tau"])):
        if tau > 0:
            a = 1.0 - np.exp(-ctx["dt_tick"] / tau)
            out[:, c] = lfilter([a], [1.0, -(1.0 - a)], sig["pressure"][:, c], zi=[(1 - a) * sig["pressure"][0, c]])[0]
    sig["pressure"] = out


def _creep(sig, v, ctx):
    th = sig["angle"]
    out = th.copy()
    for c in range(th.shape[1]):
        g, tau = float(v["fraction"][c]), float(v["tau"][c])
        if g > 0:
            a = 1.0 - np.exp(-ctx["dt_sample"] / tau)
            out[:, c] += lfilter([a * g], [1.0, -(1.0 - a)], th[:, c])
    sig["angle"] = out


PI_WIDTHS = (0.25, 0.5, 0.75, 1.0)   # play widths of the Prandtl-Ishlinskii operator, as fractions of `width`


# Prandtl-Ishlinskii hysteresis on the quasi-static angle the modelled pressure asks for; the offset it
# makes is added to the (dynamic) modelled angle.
def _hysteresis(sig, v, ctx):
    th = sig["angle"]
    qs = ctx["angle_qs"]()
    out = th.copy()
    for c in range(th.shape[1]):
        r = float(v["width"][c])
        if r > 0:
            h = np.mean([play(qs[:, c], w * r) for w in PI_WIDTHS], axis=0)
            out[:, c] += h - qs[:, c]
    sig["angle"] = out


def _stiffening(sig, v, ctx):
    th = sig["angle"]
    sig["angle"] = th / (1.0 + v["beta"] * th * th)


PAYLOAD_ITERATIONS = 3    # fixed-point passes: the load's lever depends on the drooped shape


# Gravity on a load at the tip of a constant-curvature finger mounted at `mount` rad below the horizontal: its
# moment about the base, over the bending stiffness, is torque x the lever (tip position across gravity per
# length): cos(mount) sin(theta)/theta + sin(mount) (1 - cos theta)/theta. Horizontal (mount 0) the lever is
# longest at rest, so the finger droops at rest; hanging down (mount pi/2) it vanishes at rest.
def _payload(sig, v, ctx):
    th0 = sig["angle"]
    th = th0.copy()
    for _ in range(PAYLOAD_ITERATIONS):
        th = th0 - v["torque"] * payload_lever(th, v["mount"])
    sig["angle"] = th


def payload_lever(theta, mount) -> np.ndarray:
    """Tip lever (in units of the arc length) of a constant-curvature arc of unit length bent by theta (rad), mounted
    `mount` rad below the horizontal.
    """
    t = np.asarray(theta, dtype=float)
    small = np.abs(t) < 1e-6
    ts = np.where(small, 1.0, t)
    sinc = np.where(small, 1.0 - t * t / 6.0, np.sin(ts) / ts)
    vers = np.where(small, 0.5 * t, (1.0 - np.cos(ts)) / ts)
    return np.cos(mount) * sinc + np.sin(mount) * vers


def play(x: np.ndarray, r: float) -> np.ndarray:
    """Play (backlash) operator of half-width r (unit of x): the output follows x but lags by r when x reverses."""
    y = np.empty_like(x)
    prev = float(x[0])
    xs = x.tolist()
    for i, xi in enumerate(xs):
        if xi - r > prev:
            prev = xi - r
        elif xi + r < prev:
            prev = xi + r
        y[i] = prev
    return y


def library(cfg: PlantConfig) -> list[Candidate]:
    """The candidate library for a plant config (bounds and neutral values refer to its nominal parameters; SI units).
    """
    v, t = cfg.valve, cfg.tube
    return [
        Candidate("sensor_offset_gain", "sensor", "output",
                  (Param("offset", "Pa", -30e3, 30e3, 0.0,
                         scale=3e3, doc="reading offset"),
                   Param("gain", "1", 0.7, 1.4, 1.0,
                         scale=0.05, doc="reading gain")),
                  ("pressure",), "Pressure reading p' = gain p + offset (zero drift, span error, wrong calibration).",
                  apply=_offset_gain),
        Candidate("supply_sag", "sensor", "output",
                  (Param("sag", "1", -0.15, 0.25, 0.0, scope="global",
                         scale=0.03, doc="fractional drop of the sensor supply while the pump runs"),),
                  ("pressure", "supply"), "Ratiometric sensors on a 5 V rail that sags while the pump runs "
                  "(the ADC reference does not): p' = (p + p0)(1 - sag pump) - p0, p0 = zero/slope.",
                  apply=_supply_sag),
        Candidate("sensor_lag", "sensor", "output",
                  (Param("tau", "s", 0.0, 0.3, 0.0,
                         scale=0.02, doc="extra first-order lag of the reading"),),
                  ("pressure",), "Extra first-order sensor lag (long sensor port, slow filter).",
                  apply=_sensor_lag, stage="tick", retime=True),
        Candidate("valve_timing", "valve", "plant",
                  (Param("delay_on", "s", 0.0, 0.04, v.delay_on,
                         scale=3e-3, doc="coil energised -> open"),
                   Param("delay_off", "s", 0.0, 0.04, v.delay_off,
                         scale=3e-3, doc="coil released -> closed")),
                  ("pressure", "angle", "supply"), "Valve dead times (the minimum pulse follows from them: a pulse "
                  "shorter than delay_on never opens the valve).", edits=_valve_timing,
                  # a dead time longer than the PWM's off-pulses keeps the valve open: flat ground for the
                  # gradient, so the fit starts from the best of a few dead-time pairs
                  starts=tuple({"delay_on": a, "delay_off": b} for a in (v.delay_on, 8e-3, 12e-3)
                               for b in (6e-3, 12e-3, 20e-3)), retime=True),
        Candidate("valve_flow", "valve", "plant",
                  (Param("supply_factor", "1", 0.15, 3.0, 1.0,
                         scale=0.3, doc="P->A sonic conductance / nominal"),
                   Param("supply_b", "1", 0.02, 0.6, v.critical_ratio,
                         scale=0.1, doc="P->A critical pressure ratio (the fill curve's shape near the supply)"),
                   Param("exhaust_factor", "1", 0.15, 3.0, 1.0,
                         scale=0.3, doc="A->R sonic conductance / nominal")),
                  ("pressure", "angle", "supply"), "Valve flow capacity (ISO 6358 C and b) differs from nominal: "
                  "C scales the fill and vent rates, b the shape of the fill curve as the chamber nears the supply "
                  "(what tells a valve from a weak supply when no supply pressure is logged).",
                  edits=_valve_flow),
        Candidate("supply_coupling", "pump", "plant",
                  (Param("volume_factor", "1", 0.05, 20.0, 1.0, scope="global",
                         scale=0.5, doc="supply volume (pump head, manifold, tubing to the valves) / nominal"),),
                  ("pressure", "angle", "supply"), "Channels drawing on one supply disturb each other through "
                  "its pressure: the smaller the supply volume, the deeper one channel's fill pulls the others' "
                  "supply down.", edits=_supply_coupling, min_channels=2),
        Candidate("tube", "tubing", "plant",
                  (Param("length", "m", 0.05, 6.0, t.length,
                         scale=1.0, doc="valve-to-finger tube length"),
                   Param("inner_diameter", "m", 1.0e-3, 6.0e-3, t.inner_diameter,
                         scale=0.5e-3, doc="tube bore")),
                  ("pressure", "angle", "supply"), "Tube volume and resistance (lumped: volume pi D^2 L / 4, "
                  "conductance from the bore and friction) in series with the valve.", edits=_tube, retime=True),
        Candidate("leak", "chamber", "plant",
                  (Param("conductance", "m^3/(s Pa)", 0.0, 3e-9, 0.0,
                         scale=1e-10, doc="ISO 6358 C of a leak through an orifice (b = 0.5)"),
                   Param("laminar", "m^3/(s Pa)", 0.0, 3e-9, 0.0,
                         scale=1e-10, doc="ANR flow per pascal of a leak through a porous seam or capillary")),
                  ("pressure", "angle", "supply"), "A leak from the chamber to atmosphere: an orifice (ISO 6358, "
                  "b = 0.5) and a laminar path (flow proportional to the gauge pressure) in parallel.",
                  edits=_leak),
        Candidate("pump", "pump", "plant",
                  (Param("flow_factor", "1", 0.1, 3.0, 1.0, scope="global",
                         scale=0.3, doc="free flow / nominal"),
                   Param("max_pressure", "Pa", 50e3, 1.2e6, cfg.pump.max_pressure, scope="global",
                         scale=150e3, doc="dead-head pressure")),
                  ("pressure", "angle", "supply"), "Pump curve (linear flow-pressure line: free flow and dead-head "
                  "pressure) and so the supply droop under load.", edits=_pump),
        Candidate("polytropic", "chamber", "plant",
                  (Param("index", "1", 1.0, 1.4, cfg.chamber.polytropic_index,
                         scale=0.1, doc="polytropic index of slow changes (1 isothermal)"),
                   Param("fast_index", "1", 1.0, 1.4, cfg.chamber.polytropic_index,
                         scale=0.1, doc="polytropic index of quick changes (1.4 adiabatic)"),
                   Param("thermal_rate", "1/s", 0.0, 20.0, cfg.chamber.thermal_rate,
                         scale=0.5, doc="1 / thermal time constant of the air against the chamber walls")),
                  ("pressure", "angle", "supply"), "Thermodynamics of the chamber air as a polytropic exponent that "
                  "depends on the time scale: a quick change of density moves the pressure along fast_index, and "
                  "the difference relaxes to the law of index at thermal_rate (0: the fast law alone).",
                  edits=_polytropic,
                  # from the neutral point thermal_rate has no gradient until the indices part
                  starts=tuple({"index": 1.0, "fast_index": 1.4, "thermal_rate": r} for r in (0.25, 0.5, 2.0))),
        Candidate("creep", "finger mechanics", "output",
                  (Param("fraction", "1", 0.0, 0.6, 0.0,
                         scale=0.1, doc="long-term extra angle / instantaneous angle"),
                   Param("tau", "s", 0.05, 120.0, 5.0,
                         scale=5.0, doc="creep time constant")),
                  ("angle",), "Viscoelastic creep, one time constant: tau dc/dt = fraction theta - c.",
                  apply=_creep),
        Candidate("hysteresis", "finger mechanics", "output",
                  (Param("width", "rad", 0.0, 0.6, 0.0,
                         scale=0.05, doc="half-width of the widest play operator"),),
                  ("angle",), "Rate-independent hysteresis: a Prandtl-Ishlinskii operator (four equally weighted "
                  "play operators of half-widths width x 1/4, 1/2, 3/4, 1) on the quasi-static angle of the "
                  "modelled pressure; its offset is added to the modelled angle.", apply=_hysteresis),
        Candidate("stiffening", "finger mechanics", "output",
                  (Param("beta", "1/rad^2", 0.0, 1.0, 0.0,
                         scale=0.1, doc="strain-stiffening coefficient"),),
                  ("angle",), "Strain stiffening beyond Neo-Hookean: theta' = theta / (1 + beta theta^2).",
                  apply=_stiffening),
        Candidate("payload", "finger mechanics", "output",
                  (Param("torque", "rad", -2.0, 2.0, 0.0,
                         scale=0.1, doc="load moment at the straight finger / bending stiffness"),
                   Param("mount", "rad", 0.0, np.pi / 2, 0.0,
                         scale=0.3, doc="finger axis below the horizontal at rest (0 horizontal, pi/2 hanging)")),
                  ("angle",), "Gravity on a tip load or the finger's own mass: theta' = theta - torque x lever(theta', "
                  "mount), the lever of a constant-curvature arc across gravity; nonzero at rest unless the "
                  "finger hangs.", apply=_payload,
                  starts=tuple({"torque": t, "mount": m} for t in (0.1, -0.1) for m in (0.0, 1.2))),
    ]
