"""Hidden effects of the blind truth: each changes the simulated rig (never the model TOML or the settings) and
returns its answer-key entry {name, channel, params}. Channels in answers are 1-based; None = the whole rig."""
from __future__ import annotations

import numpy as np

from .rigs import K0, RHO_ANR, Rig

IN_LIBRARY = ("sensor_offset_gain", "supply_sag", "sensor_lag", "valve_timing", "valve_flow", "tube", "leak",
              "pump", "polytropic", "creep", "hysteresis", "stiffening", "payload", "supply_coupling")
OUT_OF_LIBRARY = ("sticky_valve", "sensor_emi", "tube_kink", "pump_brownout", "sensor_warmup_drift",
                  "wall_bulge")
# Effects on one component are not paired in two-effect cases.
GROUP = {"supply_sag": "supply", "pump": "supply", "supply_coupling": "supply",
         "valve_timing": "valve", "valve_flow": "valve", "sensor_offset_gain": "sensor", "sensor_lag": "sensor",
         "creep": "finger", "hysteresis": "finger", "stiffening": "finger", "payload": "finger",
         "leak": "chamber", "polytropic": "chamber", "tube": "tube"}
FINGER_EFFECTS = {"creep", "hysteresis", "stiffening", "payload", "tube_kink", "wall_bulge"}


def _u(rng, a, b):
    return float(rng.uniform(a, b))


def applicable(name: str, rig: Rig) -> bool:
    """Whether the effect can occur on this rig."""
    pump_supply = rig.glob["supply_kind"] == 0
    if name in ("pump", "pump_brownout"):
        return pump_supply
    if name == "supply_coupling":     # needs a supply that sits high enough to drive large fill flows
        return rig.nch >= 2 and (rig.glob["supply_kind"] == 1 or bool(rig.glob["exhaust_valves"]))
    if name == "polytropic":          # the chamber's heat exchange shows in fast fills and in holds
        return rig.glob["supply_kind"] == 1 and bool(rig.glob["exhaust_valves"])
    return True


def _channel(rng, rig: Rig) -> int:
    return int(rng.integers(0, rig.nch))


def apply(name: str, rig: Rig, rng: np.random.Generator) -> dict:
    """Applies effect `name` to rig (in place) and returns its answer entry."""
    return _EFFECTS[name](rig, rng)


def _sensor_offset_gain(rig, rng):
    c = _channel(rng, rig)
    ch = rig.chans[c]
    kind = rng.choice(["offset", "gain", "both"])
    off = gain = 0.0
    params = {}
    if kind in ("offset", "both"):
        off = float(rng.choice([-1, 1])) * _u(rng, 0.005, 0.010)
        ch["s_zero"] += off
        params["offset_Pa"] = off / ch["s_slope"]
    if kind in ("gain", "both"):
        gain = 1.0 + float(rng.choice([-1, 1])) * _u(rng, 0.05, 0.10)
        ch["s_slope"] *= gain
        params["gain_factor"] = gain
    params["form"] = "true ratiometric transfer differs from the model's (zero shift / span error)"
    return {"name": "sensor_offset_gain", "channel": c + 1, "params": params}


def _supply_sag(rig, rng):
    g = rig.glob
    if g["supply_kind"] == 0:
        f = _u(rng, 0.2, 0.35)
        g["v_tank"] = max(1e-6, (g["v_tank"] + g["v_man"]) * f - g["v_man"])
        params = {"supply_volume_factor": f, "supply_volume_m3": g["v_tank"] + g["v_man"],
                  "form": "less buffer volume between pump and valves than stated"}
    else:
        f = _u(rng, 3.0, 5.0)
        fl = _u(rng, 0.35, 0.55)
        g["reg_kx"] /= f
        g["reg_area"] *= fl
        params = {"droop_factor": f, "flow_limit_factor": fl,
                  "form": "regulator droops more and passes less flow than stated (proportional main valve)"}
    return {"name": "supply_sag", "channel": None, "params": params}


def _sensor_lag(rig, rng):
    c = _channel(rng, rig)
    tau = _u(rng, 6e-3, 15e-3)
    rig.chans[c]["s_tau2"] = tau
    return {"name": "sensor_lag", "channel": c + 1,
            "params": {"pole_s": tau, "extra_delay_s": 2 * tau, "form": "two extra cascaded first-order poles"}}


def _valve_timing(rig, rng):
    c = _channel(rng, rig)
    ch = rig.chans[c]
    don, doff = _u(rng, 2.5e-3, 5e-3), _u(rng, 1.5e-3, 4e-3)
    ch["on_dead"] += don
    ch["off_dead"] += doff
    if ch["pair22"]:
        ch["xon_dead"] += don
        ch["xoff_dead"] += doff
    return {"name": "valve_timing", "channel": c + 1,
            "params": {"extra_on_delay_s": don, "extra_off_delay_s": doff,
                       "form": "longer armature dead times (weak coil drive / residual magnetism)"}}


def _valve_flow(rig, rng):
    c = _channel(rng, rig)
    ch = rig.chans[c]
    f = _u(rng, 0.4, 0.6)
    side = str(rng.choice(["supply", "supply", "exhaust", "both"]))
    if side in ("supply", "both"):
        ch["area_sup"] *= f
    if side in ("exhaust", "both"):
        ch["area_exh"] *= f
    return {"name": "valve_flow", "channel": c + 1,
            "params": {"area_factor": f, "side": side, "form": "partly blocked seat: nozzle area reduced"}}


def _tube(rig, rng):
    c = _channel(rng, rig)
    ch = rig.chans[c]
    if rng.random() < 0.5:
        f = _u(rng, 2.5, 4.0)
        ch["tube_len"] *= f
        params = {"length_m": ch["tube_len"], "length_factor": f}
    else:
        f = _u(rng, 0.55, 0.7)
        ch["tube_d"] *= f
        params = {"inner_diameter_m": ch["tube_d"], "diameter_factor": f}
    params["form"] = "distributed line (lumped segments, laminar + turbulent friction)"
    return {"name": "tube", "channel": c + 1, "params": params}


def _leak(rig, rng):
    c = _channel(rng, rig)
    ch = rig.chans[c]
    # m^3/s ANR at 200 kPa: a rig that holds shows a small leak; a PWM-vented 3/2 rig only a larger one
    if rig.glob["exhaust_valves"]:
        q0 = _u(rng, 0.3, 1.0) * 1e-3 / 60.0
    elif rig.glob["supply_kind"] == 0:
        q0 = _u(rng, 1.0, 2.5) * 1e-3 / 60.0
    else:
        q0 = _u(rng, 2.0, 5.0) * 1e-3 / 60.0
    phi = _u(rng, 0.2, 0.8)                     # laminar share of the pressure drop at 200 kPa
    dp0 = 200e3
    ch["leak_a"] = phi * dp0 / q0
    ch["leak_b"] = (1 - phi) * dp0 / q0 ** 2
    return {"name": "leak", "channel": c + 1,
            "params": {"flow_at_200kPa_L_per_min": q0 * 6e4, "laminar_share": phi,
                       "form": "porous seam + pinhole: dp = a Q + b Q|Q|"}}


def _pump(rig, rng):
    g = rig.glob
    fd = _u(rng, 0.55, 0.7)
    fe = _u(rng, 1.4, 1.9)
    g["disp"] *= fd
    g["eps"] *= fe
    dead = g["p_atm"] * ((1 + 1 / g["eps"]) ** g["n_poly"]) - g["p_atm"]
    return {"name": "pump", "channel": None,
            "params": {"displacement_factor": fd, "clearance_factor": fe, "dead_head_Pa": dead,
                       "form": "worn diaphragm and leaky check valves: less stroke volume, more re-expansion"}}


def _polytropic(rig, rng):
    f = _u(rng, 0.03, 0.1) if rng.random() < 0.5 else _u(rng, 30.0, 100.0)
    for ch in rig.chans:
        ch["ha"] *= f
    return {"name": "polytropic", "channel": None,
            "params": {"wall_heat_transfer_factor": f, "wall_heat_transfer_W_per_K": rig.chans[0]["ha"],
                       "form": "energy equation with a different wall heat transfer (an insulated chamber, or a "
                               "textile/foam insert that keeps the air near wall temperature)"}}


def _creep(rig, rng):
    k1, t1 = _u(rng, 0.2, 0.4), _u(rng, 0.3, 1.0)
    k2, t2 = _u(rng, 0.15, 0.3), _u(rng, 3.0, 10.0)
    for ch in rig.chans:
        ch["prony_k"] = [k1 * K0, k2 * K0]
        ch["prony_tau"] = [t1, t2]
    return {"name": "creep", "channel": None,
            "params": {"prony": [[k1, t1], [k2, t2]],
                       "form": "Prony series (two Maxwell branches) on the bending stiffness, relative to k0"}}


def _hysteresis(rig, rng):
    kh, zmax = _u(rng, 0.3, 0.6), _u(rng, 0.4, 0.8)
    for ch in rig.chans:
        ch["bw_k"] = kh * K0
        ch["bw_zmax"] = zmax
        ch["bw_n"] = 1.5
    return {"name": "hysteresis", "channel": None,
            "params": {"bouc_wen_stiffness_ratio": kh, "z_max_rad": zmax, "n": 1.5,
                       "torque_amplitude_Nm": kh * K0 * zmax, "form": "Bouc-Wen element in the finger's bending"}}


def _stiffening(rig, rng):
    lim = _u(rng, 3.0, 3.8)
    for ch in rig.chans:
        ch["th_lim"] = lim
    return {"name": "stiffening", "channel": None,
            "params": {"limit_angle_rad": lim, "nominal_limit_angle_rad": 6.5,
                       "form": "limiting-stretch stiffening k0 th / (1 - (th/th_lim)^2) reached earlier"}}


def _payload(rig, rng):
    c = _channel(rng, rig) if rng.random() < 0.6 else None
    m = _u(rng, 0.02, 0.06)
    targets = range(rig.nch) if c is None else [c]
    for i in targets:
        rig.chans[i]["m_tip"] = m
        rig.chans[i]["inertia"] += m * rig.chans[i]["length"] ** 2
    return {"name": "payload", "channel": None if c is None else c + 1,
            "params": {"tip_mass_kg": m, "mount": rig.mount,
                       "form": "gravity on the constant-curvature finger's shape, tip mass (acts at rest too)"}}


def _supply_coupling(rig, rng):
    g = rig.glob
    dp = _u(rng, 40e3, 90e3)
    m = 30e-3 / 60.0 * RHO_ANR
    g["man_a"] = 0.2 * dp / m
    g["man_b"] = 0.8 * dp / m ** 2
    return {"name": "supply_coupling", "channel": None,
            "params": {"feed_drop_Pa_at_30_L_per_min": dp,
                       "form": "narrow common feed between supply volume and valve manifold"}}


def _sticky_valve(rig, rng):
    c = _channel(rng, rig)
    p = _u(rng, 0.15, 0.35)
    rig.chans[c]["stick_prob"] = p
    return {"name": "sticky_valve", "channel": c + 1,
            "params": {"miss_probability": p, "form": "armature sticks shut for a whole pulse at random"}}


def _sensor_emi(rig, rng):
    c = _channel(rng, rig)
    rig.chans[c]["emi_prob"] = _u(rng, 0.3, 0.6)
    rig.chans[c]["emi_amp"] = _u(rng, 30, 80)
    return {"name": "sensor_emi", "channel": c + 1,
            "params": {"spike_probability_per_coil_edge": rig.chans[c]["emi_prob"],
                       "spike_counts": rig.chans[c]["emi_amp"], "form": "ADC spikes at coil/pump switching edges"}}


def _tube_kink(rig, rng):
    c = _channel(rng, rig)
    th, f = _u(rng, 1.2, 2.0), _u(rng, 0.08, 0.2)
    rig.chans[c]["kink_theta"] = th
    rig.chans[c]["kink_factor"] = f
    return {"name": "tube_kink", "channel": c + 1,
            "params": {"bend_angle_rad": th, "area_factor": f,
                       "form": "the tube kinks midway once the finger bends past an angle"}}


def _pump_brownout(rig, rng):
    g = rig.glob
    g["r_batt"] = _u(rng, 1.5, 3.0)
    g["batt_drain"] = _u(rng, 0.08, 0.2)
    g["batt_min"] = 6.0
    return {"name": "pump_brownout", "channel": None,
            "params": {"battery_resistance_ohm": g["r_batt"], "drain_V_per_s": g["batt_drain"],
                       "form": "battery sags with pump current and runs down"}}


def _sensor_warmup_drift(rig, rng):
    c = _channel(rng, rig)
    amp = float(rng.choice([-1, 1])) * _u(rng, 0.008, 0.015)
    tau = _u(rng, 5.0, 15.0)
    rig.chans[c]["drift_amp"] = amp
    rig.chans[c]["drift_tau"] = tau
    return {"name": "sensor_warmup_drift", "channel": c + 1,
            "params": {"drift_Pa": amp / rig.chans[c]["s_slope"], "time_constant_s": tau,
                       "form": "zero drifts exponentially as the sensor warms (from each log's start)"}}


def _wall_bulge(rig, rng):
    from .excitation import reachable_pressure
    c = _channel(rng, rig)
    rig.chans[c]["bulge_p"] = _u(rng, 0.3, 0.6) * reachable_pressure(rig)
    rig.chans[c]["bulge_c"] = _u(rng, 0.8e-11, 1.5e-11)
    return {"name": "wall_bulge", "channel": c + 1,
            "params": {"onset_Pa": rig.chans[c]["bulge_p"], "extra_compliance_m3_per_Pa": rig.chans[c]["bulge_c"],
                       "form": "a thin wall balloons above an onset pressure (aneurysm)"}}


_EFFECTS = {
    "sensor_offset_gain": _sensor_offset_gain, "supply_sag": _supply_sag, "sensor_lag": _sensor_lag,
    "valve_timing": _valve_timing, "valve_flow": _valve_flow, "tube": _tube, "leak": _leak, "pump": _pump,
    "polytropic": _polytropic, "creep": _creep, "hysteresis": _hysteresis, "stiffening": _stiffening,
    "payload": _payload, "supply_coupling": _supply_coupling,
    "sticky_valve": _sticky_valve, "sensor_emi": _sensor_emi, "tube_kink": _tube_kink,
    "pump_brownout": _pump_brownout, "sensor_warmup_drift": _sensor_warmup_drift, "wall_bulge": _wall_bulge,
}
assert set(_EFFECTS) == set(IN_LIBRARY) | set(OUT_OF_LIBRARY)
