"""Nominal rigs of the blind truth: drawn parts (with unit-to-unit scatter only where the model TOML states the
drawn value), the board's settings, and the PlantConfig TOML that describes the rig as closely as it allows."""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

R_GAS = 287.05
GAMMA = 1.4
RHO_ANR = 1.185
T_ANR = 293.15
CHOKE = math.sqrt(GAMMA / (R_GAS * T_ANR)) * 0.5787047   # nozzle choked mass flow per (area x inlet pressure)

# The paper's final finger: 115 mm long, 20 mm wide, 14 mm high, eight 14 x 3 x 10 mm airbags.
FINGER_LENGTH = 0.115
BAG_VOLUME = 8 * 14e-3 * 3e-3 * 10e-3
FINGER_SOLID = FINGER_LENGTH * 20e-3 * 14e-3 - BAG_VOLUME
GV = 14e-3 * 10e-3 * 7e-3          # m^3/rad: airbag section b H times its centroid's distance from the inner face
K0 = 0.03                          # N m/rad, small-angle bending stiffness (EI/L of the silicone section)
TH_LIM = 6.5                       # rad, limiting bend of the stiffening law

MOUNTS = {
    "hanging": (-math.pi / 2, 1.0, "fingers hanging down, bending sideways"),
    "bench_up": (0.0, 1.0, "finger clamped horizontally on the bench, bending upwards"),
    "bench_down": (0.0, -1.0, "finger clamped horizontally on the bench, bending downwards"),
}


# ISO 6358 critical ratio b that best matches the isentropic nozzle law (least squares on the subsonic branch).
def _iso_b() -> float:
    pr = np.linspace(0.53, 0.99, 200)
    nozzle = np.sqrt(2 * GAMMA / (GAMMA - 1) * (pr ** (2 / GAMMA) - pr ** ((GAMMA + 1) / GAMMA))) / 0.5787047 \
        / math.sqrt(GAMMA)
    best, err = 0.5, 1e9
    for b in np.linspace(0.2, 0.528, 400):
        iso = np.sqrt(np.clip(1 - ((pr - b) / (1 - b)) ** 2, 0, None))
        e = float(np.sum((iso - nozzle) ** 2))
        if e < err:
            best, err = float(b), e
    return best


ISO_B = _iso_b()


def conductance_of_area(area: float) -> float:
    """ISO 6358 sonic conductance C (m^3/(s Pa) ANR) with the same choked flow as a nozzle of `area`."""
    return area * CHOKE / RHO_ANR


@dataclass
class Rig:
    """A drawn rig: its kind, channel count, global and per-channel truth parameters (SI units), firmware settings,
    nominal model, mount and notes.
    """
    kind: str                      # "pump", "regulated", "hold"
    nch: int
    glob: dict
    chans: list[dict]
    settings: dict
    model: dict
    mount: str
    angles: bool
    text: str = ""
    notes: dict = field(default_factory=dict)

    def copy(self) -> "Rig":
        """A deep copy of the rig."""
        return copy.deepcopy(self)


def _u(rng, a, b):
    return float(rng.uniform(a, b))


def draw_rig(rng: np.random.Generator, kind: str, nch: int) -> Rig:
    """Draws a nominal rig of the given kind with nch channels (SI units)."""
    p_atm = _u(rng, 99.0e3, 103.0e3)
    temp = _u(rng, 290.0, 297.0)
    pair22 = kind == "hold"
    supply_kind = 1 if kind == "regulated" else (int(rng.random() < 0.3) if kind == "hold" else 0)
    area_sup = 0.904e-6 * _u(rng, 0.8, 1.2)
    area_exh = 0.904e-6 * _u(rng, 0.8, 1.2)
    on_dead, on_stroke = 2.6e-3 * _u(rng, 0.85, 1.15), 1.6e-3 * _u(rng, 0.8, 1.2)
    off_dead, off_stroke = 1.3e-3 * _u(rng, 0.85, 1.15), 1.2e-3 * _u(rng, 0.8, 1.2)
    tube_len = _u(rng, 0.3, 1.0)
    tube_d = float(rng.choice([2.0e-3, 2.5e-3, 2.5e-3, 4.0e-3]))
    dead = _u(rng, 0.3e-6, 1.0e-6)
    c_wall = 2.0e-12 * _u(rng, 0.6, 1.5)
    ha = _u(rng, 0.015, 0.05)
    density = 1100.0 * _u(rng, 0.95, 1.05)
    zeta = _u(rng, 0.3, 0.6)
    mass = density * FINGER_SOLID
    inertia = mass * FINGER_LENGTH ** 2 / 3.0
    mount = str(rng.choice(list(MOUNTS)))
    phi0, bend_sign, mount_text = MOUNTS[mount]
    s_zero = 0.04 + float(rng.normal(0, 0.0015))
    s_slope = 1.2858e-6 * (1 + float(rng.normal(0, 0.012)))
    noise_v = _u(rng, 0.002, 0.004)
    sense_tau = 1.0e-3
    pwm_hz = float(rng.choice([20.0, 20.0, 20.0, 25.0, 40.0, 10.0]))
    min_pulse = float(rng.choice([0.004, 0.004, 0.003, 0.005]))
    filter_tau = float(rng.choice([0.002, 0.002, 0.005, 0.01, 0.02]))
    per_channel_timing = rng.random() < 0.25
    channel_filter = [filter_tau if not per_channel_timing else float(rng.choice([0.002, 0.005, 0.01]))
                      for _ in range(nch)]
    channel_min_pulse = [min_pulse if not per_channel_timing else float(rng.choice([0.003, 0.004, 0.006]))
                         for _ in range(nch)]
    period = int(round(1000.0 / pwm_hz))
    supply_fitted = int(supply_kind == 1 or rng.random() < 0.4)

    chans = []
    set_zero, set_slope, cal_offset, cal_gain, kp, ki, kd, kff, rate = ([] for _ in range(9))
    calibrated = rng.random() < 0.5
    for i in range(nch):
        if calibrated:
            z = s_zero + float(rng.normal(0, 0.0003))
            sl = s_slope * (1 + float(rng.normal(0, 0.003)))
        else:
            z, sl = 0.04, 1.2858e-6
        co = float(rng.choice([0.0, 0.0, 0.0, float(rng.uniform(-600, 600))]))
        cg = float(rng.choice([1.0, 1.0, 1.0, float(rng.uniform(0.98, 1.02))]))
        set_zero.append(z); set_slope.append(sl); cal_offset.append(co); cal_gain.append(cg)
        kp.append(float(rng.choice([2e-5, 2e-5, _u(rng, 1e-5, 3e-5)])))
        ki.append(float(rng.choice([2e-4, 2e-4, _u(rng, 1e-4, 4e-4)])))
        kd.append(0.0)
        kff.append(float(rng.choice([0.0, 0.0, 0.0, 1e-6])))
        rate.append(float(rng.choice([0.0, 0.0, 0.0, 200e3])))
        tau = channel_filter[i]
        alpha = 256 if tau <= 0 else max(1, min(256, int(round(256 * (1 - math.exp(-1e-3 / min(tau, 0.255)))))))
        chans.append(dict(
            pair22=int(pair22), area_sup=area_sup, area_exh=area_exh,
            on_dead=on_dead, on_stroke=on_stroke, off_dead=off_dead, off_stroke=off_stroke,
            xon_dead=on_dead, xon_stroke=on_stroke, xoff_dead=off_dead, xoff_stroke=off_stroke,
            stick_prob=0.0, tube_len=tube_len, tube_d=tube_d, tube_f=0.03, kink_theta=99.0, kink_factor=1.0,
            v0=BAG_VOLUME + dead, gv=GV, c_wall=c_wall, bulge_p=1e9, bulge_c=0.0, ha=ha, leak_a=0.0, leak_b=0.0,
            inertia=inertia, damping=2 * zeta * math.sqrt(K0 * inertia), k0=K0, th_lim=TH_LIM,
            prony_k=[0.0, 0.0], prony_tau=[1.0, 1.0], bw_k=0.0, bw_zmax=0.1, bw_n=1.0,
            mass=mass, length=FINGER_LENGTH, m_tip=0.0, phi0=phi0, bend_sign=bend_sign,
            sense_at_valve=0, s_zero=s_zero, s_slope=s_slope, s_noise=noise_v / 5.0, s_tau=sense_tau,
            s_tau2=0.0, drift_amp=0.0, drift_tau=10.0, emi_prob=0.0, emi_amp=0.0,
            set_zero=z, set_slope=sl, cal_gain=cg, cal_offset=co, kp=kp[-1], ki=ki[-1], kd=0.0, kff=kff[-1],
            rate_limit=rate[-1], p_max=550e3, filter_alpha=alpha,
            min_pulse_ticks=int(math.ceil(channel_min_pulse[i] * 1000 - 1e-9)),
            phase=(nch - 1 - i) * (period // nch)))

    glob = dict(n_sub=10, supply_kind=supply_kind, supply_fitted=supply_fitted, exhaust_valves=int(pair22),
                period_ticks=period, p_atm=p_atm, temp=temp, man_a=1e5, man_b=0.0,
                v_batt=12.0, r_batt=0.05, batt_drain=0.0, batt_min=0.0, pump_duty=1.0, pump_idle=2.0,
                sup_zero=0.04, sup_slope=1.2858e-6, sup_set_zero=0.04, sup_set_slope=1.2858e-6,
                sup_noise=noise_v / 5.0, t0=0.0, seed=int(rng.integers(1, 2 ** 62)),
                p_line=0.0, p_set=0.0, reg_area=0.0, reg_exh_area=0.0, reg_kx=0.0, reg_tau=0.1, reg_tau_valve=0.005)
    supply_volume = _u(rng, 10e-6, 40e-6)
    glob["v_man"] = 1.0e-6
    glob["v_tank"] = supply_volume - glob["v_man"]
    model_pump = dict(free_flow=3.0e-3 / 60.0, max_pressure=600e3, supply_volume=supply_volume,
                      nominal_voltage=12.0, spinup_time=0.0)
    model_supply = dict(kind="pump")
    supply_on, supply_off = 400e3, 550e3
    if supply_kind == 0:
        free_flow = _u(rng, 2.5, 4.0) * 1e-3 / 60.0
        dead_head = _u(rng, 450e3, 600e3)          # below p_trip (620 kPa): a fill never trips the board
        spin = _u(rng, 0.02, 0.08)
        pump = design_pump(free_flow, dead_head, spin, p_atm, temp)
        glob.update(pump)
        model_pump.update(free_flow=free_flow, max_pressure=dead_head, spinup_time=spin)
        supply_off = min(550e3, 0.9 * dead_head)
        supply_on = supply_off - 150e3
        supply_text = (f"DC diaphragm pump ({free_flow * 6e4:.2f} L/min free flow, {dead_head / 1e3:.0f} kPa dead head, "
                       f"motor spin-up {spin * 1e3:.0f} ms) into {supply_volume * 1e6:.0f} cm^3 of head, manifold and tubing")
    else:
        p_set = _u(rng, 0.3e6, 0.6e6)
        p_line = max(0.7e6, p_set + 0.15e6)
        q_limit = _u(rng, 20.0, 100.0) * 1e-3 / 60.0               # m^3/s ANR at full opening
        droop_full = _u(rng, 15e3, 50e3)                            # Pa lost at the flow limit
        tau = _u(rng, 0.03, 0.15)
        # main valve area giving q_limit from the line into the set pressure
        pr = (p_set + p_atm) / (p_line + p_atm)
        psi = math.sqrt(2 * GAMMA / (GAMMA - 1) * (pr ** (2 / GAMMA) - pr ** ((GAMMA + 1) / GAMMA))) \
            if pr > 0.5282817877 else math.sqrt(GAMMA) * 0.5787047
        area = q_limit * RHO_ANR / ((p_line + p_atm) * psi / math.sqrt(R_GAS * temp))
        glob.update(supply_kind=1, p_line=p_line, p_set=p_set, reg_area=area, reg_exh_area=0.3 * area,
                    reg_kx=1.0 / droop_full, reg_tau=tau, reg_tau_valve=0.005, disp=0.0, eps=0.0, n_poly=1.2,
                    load_frac=0.0, motor_r=1.0, motor_k=0.03, motor_j=1e-5, motor_b=0.0, motor_tc=0.0)
        model_supply = dict(kind="regulated", set_pressure=p_set, flow_limit=q_limit, droop=droop_full / q_limit,
                            response_time=tau)
        supply_text = (f"regulated shop air (ITV-type electro-pneumatic regulator at {p_set / 1e3:.0f} kPa from a "
                       f"{p_line / 1e3:.0f} kPa line, {q_limit * 6e4:.0f} L/min, {droop_full / 1e3:.0f} kPa droop at full flow, "
                       f"{tau * 1e3:.0f} ms response) into {supply_volume * 1e6:.0f} cm^3")
    glob.update(supply_on=supply_on, supply_off=supply_off)

    settings = {
        "sensor_zero": set_zero, "sensor_slope": set_slope, "cal_offset": cal_offset, "cal_gain": cal_gain,
        "p_max": [550e3] * nch, "p_trip": [620e3] * nch, "kp": kp, "ki": ki, "kd": kd, "kff": kff,
        "rate_limit": rate, "band": [5000.0] * nch, "pwm_hz": pwm_hz,
        "min_pulse": channel_min_pulse if per_channel_timing else min_pulse, "hit_time": 0.0, "hold_duty": 1.0,
        "link_timeout": 0.5, "trip_time": 0.05, "sensor_low": 0.01, "sensor_high": 0.985,
        "supply_on": supply_on, "supply_off": supply_off, "supply_fitted": float(supply_fitted),
        "exhaust_valve": float(pair22), "filter_tau": channel_filter if per_channel_timing else filter_tau,
        "pump_idle": 2.0, "supply_zero": 0.04, "supply_slope": 1.2858e-6, "pump_duty": 1.0,
    }
    c_sup, c_exh = conductance_of_area(area_sup), conductance_of_area(area_exh)
    delay_on, delay_off = on_dead + on_stroke / 2, off_dead + off_stroke / 2
    model = {
        "channels": nch, "p_atm": p_atm, "temperature": temp, "seed": 0,
        "mechanics": {"density": density, "damping_ratio": zeta},
        "pump": model_pump,
        "supply": model_supply,
        "valve": {"kind": "2/2" if pair22 else "3/2", "conductance": c_sup, "critical_ratio": ISO_B,
                  "exhaust_conductance": c_exh, "exhaust_critical_ratio": ISO_B,
                  "delay_on": delay_on, "delay_off": delay_off},
        "exhaust_valve": {"conductance": c_exh, "critical_ratio": ISO_B, "delay_on": delay_on, "delay_off": delay_off},
        "tube": {"length": tube_len, "inner_diameter": tube_d, "friction_factor": 0.03},
        "chamber": {"law": "energy", "wall_heat_transfer": ha, "dead_volume": dead, "wall_compliance": c_wall,
                    "leak_conductance": 0.0, "laminar_leak": 0.0},
        "sensor": {"vcc": 5.0, "offset": s_zero, "gain": s_slope, "noise": noise_v, "time_constant": sense_tau,
                   "supply_sensor": bool(supply_fitted)},
    }
    valve_text = ("2/2 supply + 2/2 exhaust valve pairs (VQ110U-class)" if pair22 else "3/2 valves (VQ110U-class)")
    text = (f"{nch}-channel gripper: {supply_text}; {valve_text}, {tube_len:.2f} m of {tube_d * 1e3:.1f} mm ID tube "
            f"to each finger; MPX5700-type sensor at the finger inlet; finger of the seed paper's final design, "
            f"{mount_text}; supply sensor {'fitted' if supply_fitted else 'not fitted'}")
    return Rig(kind=kind, nch=nch, glob=glob, chans=chans, settings=settings, model=model, mount=mount,
               angles=bool(rng.random() < 0.6), text=text)


def design_pump(free_flow: float, dead_head: float, spinup: float, p_atm: float, temp: float) -> dict:
    """DC motor + diaphragm pump parameters giving the free flow (m^3/s ANR), dead head (Pa gauge) and spin-up
    time constant (s) asked for; the flow falls with pressure through the clearance volume (re-expansion)."""
    n_poly = 1.2
    eps = 1.0 / (((dead_head + p_atm) / p_atm) ** (1.0 / n_poly) - 1.0)
    v_nom = 12.0
    k = 0.036
    r = 3.0
    b = 2e-6
    tc = 2e-3
    omega = (k * v_nom / r - tc) / (k * k / r + b)
    rho_atm = p_atm / (R_GAS * temp)
    disp = free_flow * RHO_ANR / (rho_atm * omega)
    j = spinup * (k * k / r + b)
    return dict(disp=disp, eps=eps, n_poly=n_poly, load_frac=0.6, motor_r=r, motor_k=k, motor_j=j, motor_b=b,
                motor_tc=tc)


def model_toml(model: dict) -> str:
    """The PlantConfig TOML text of a model dict (tables after top-level keys)."""
    from ..plant.config import dumps_toml
    return dumps_toml(model)
