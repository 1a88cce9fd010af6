"""The plant's rig options: regulated supply (ideal, flow limit, droop, response time), pump spin-up, the
energy-equation chamber and its barotropic limit, per-channel parameters, replayed 2/2 exhaust commands."""
import numpy as np
import pytest

from softgrip.plant import Plant, PlantConfig
from softgrip.plant import layout as L
from softgrip.plant.config import RHO_ANR


def run(plant, seconds, valves, pump=1.0, dt=1e-3, exhaust=None):
    out = None
    for _ in range(int(round(seconds / dt))):
        out = plant.step(dt, valves, pump, exhaust)
    return out


def regulated(**kw):
    cfg = PlantConfig()
    cfg.channels = 1
    cfg.supply.kind = "regulated"
    for k, v in kw.items():
        setattr(cfg.supply, k, v)
    return cfg


def test_c_kernel_matches_reference_on_every_rig_option():
    cfg = regulated(set_pressure=3e5, flow_limit=2e-5, droop=2e8, response_time=0.02)
    cfg.channels, cfg.valve.kind = 3, "2/2"
    cfg.chamber.law = "energy"
    cfg.chamber.wall_heat_transfer = [0.0, 0.15, 5.0]
    cfg.tube.length = [0.3, 0.5, 1.0]
    pump_cfg = PlantConfig()
    pump_cfg.channels, pump_cfg.pump.spinup_time, pump_cfg.chamber.law = 2, 0.04, "energy"
    for conf in (cfg, pump_cfg):
        c, py = Plant(conf, kernel="c"), Plant(conf, kernel="python")
        n = conf.channels
        rng = np.random.default_rng(11)
        for _ in range(250):
            v, x = rng.random(n) < 0.5, rng.random(n) < 0.3
            pump, dt = float(rng.random() < 0.6), float(rng.uniform(2e-4, 3e-3))
            oc, op = c.step(dt, v, pump, x), py.step(dt, v, pump, x)
        assert np.allclose(c.S, py.S, rtol=1e-9, atol=1e-12)
        assert np.allclose(c.GS, py.GS, rtol=1e-9, atol=1e-15)
        assert np.any(np.abs(c.S[:, L.S_TR] - 1.0) > 1e-3)          # the energy law moved the temperature


def test_ideal_regulated_supply_holds_its_set_pressure_and_fills_to_it():
    plant = Plant(regulated(set_pressure=4e5))
    assert plant.supply_pressure() == pytest.approx(4e5, rel=1e-9)   # a shop line is up before the log starts
    ps = [plant.step(1e-3, [True], 0.0).supply_pressure for _ in range(2000)]
    assert np.allclose(ps, 4e5, rtol=1e-9) and plant.S[0, L.S_P] == pytest.approx(4e5, rel=2e-3)


def test_regulated_mass_balance():
    plant = Plant(regulated(set_pressure=3e5, flow_limit=1e-5, droop=1e9, response_time=0.01))
    m0 = plant.air_mass()
    rng = np.random.default_rng(2)
    for _ in range(2000):
        plant.step(1e-3, rng.random(1) < 0.5, 0.0)
    g = plant.state["global"]
    assert abs(plant.air_mass() - (m0 + g[L.GS_IN] - g[L.GS_OUT])) < 1e-9 * m0


def test_flow_limit_sags_the_supply_while_filling_and_droop_is_linear_in_flow():
    ideal, limited = Plant(regulated(set_pressure=4e5)), Plant(regulated(set_pressure=4e5, flow_limit=5e-6))
    p_lim = [limited.step(1e-3, [True], 0.0) for _ in range(300)]
    p_ideal = [ideal.step(1e-3, [True], 0.0) for _ in range(300)]
    assert min(o.supply_pressure for o in p_lim) < 0.8 * 4e5          # 0.3 L/min cannot keep up with the fill
    assert p_lim[100].pressure[0] < 0.8 * p_ideal[100].pressure[0]
    assert np.all(np.abs(limited.GS[L.GS_QREG]) <= 5e-6 * RHO_ANR * (1 + 1e-12))
    # droop: a steady leak draws q; the regulated pressure settles at set - droop q
    cfg = regulated(set_pressure=3e5, droop=4e8)
    cfg.chamber.leak_conductance = 0.02e-3 / 1e5
    plant = Plant(cfg)
    out = run(plant, 3.0, [True], 0.0, dt=2e-3)
    q_anr = plant.GS[L.GS_QREG] / RHO_ANR
    assert q_anr > 1e-5
    assert out.supply_pressure == pytest.approx(3e5 - 4e8 * q_anr, rel=1e-3)


def test_regulator_response_time_is_first_order():
    cfg = regulated(set_pressure=3e5, droop=2e8, response_time=0.05)
    cfg.valve.kind = "2/2"
    plant = Plant(cfg)
    run(plant, 0.3, [True], 0.0, exhaust=[False])                      # fill; the flow settles at ~0
    base = plant.supply_pressure()
    cap = plant.GS[L.GS_MS] / (plant.GP[L.G_K] * (base + plant.GP[L.G_PATM]))
    # a load step: the supply valve stays open and the exhaust opens, a steady through-flow
    p = np.array([plant.step(1e-3, [True], 0.0, [True]).supply_pressure for _ in range(600)])
    final = p[-1]
    assert final < base - 2e3
    i63 = int(np.argmax(p <= base + 0.632 * (final - base)))
    tc = 0.05 + 2e8 / RHO_ANR * cap
    assert 0.8 * tc <= (i63 + 1) * 1e-3 - 3.5e-3 <= 1.3 * tc           # one time constant after the valve opens


def test_pump_spinup_lag():
    cfg = PlantConfig()
    cfg.channels, cfg.pump.spinup_time = 1, 0.05
    slow, fast = Plant(cfg), Plant(PlantConfig(channels=1))
    run(slow, 0.05, [False], 1.0, dt=1e-4)
    run(fast, 0.05, [False], 1.0, dt=1e-4)
    ratio = slow.GS[L.GS_IN] / fast.GS[L.GS_IN]
    # integral of (1 - exp(-t/tau)) over one tau: tau (1 - (1 - e^-1)) = e^-1 tau
    assert ratio == pytest.approx(np.exp(-1.0), rel=0.05)
    assert slow.GS[L.GS_SPIN] == pytest.approx(1 - np.exp(-1.0), rel=1e-3)


def _fill_and_hold(law, k=1.0, ha=0.15, seconds=0.25):
    cfg = PlantConfig()
    cfg.channels, cfg.valve.kind = 1, "2/2"
    cfg.chamber.law, cfg.chamber.polytropic_index, cfg.chamber.wall_heat_transfer = law, k, ha
    plant = Plant(cfg)
    fill = [plant.step(1e-3, [True], 1.0, [False]).pressure[0] for _ in range(int(seconds * 1000))]
    hold = [plant.step(1e-3, [False], 0.0, [False]).pressure[0] for _ in range(1500)]
    return np.array(fill + hold), plant


def test_energy_law_tends_to_the_barotropic_law():
    # the supply node is barotropic with the same index (k = 1) in every run, so only the chamber law differs
    iso, _ = _fill_and_hold("barotropic")
    limit, plant = _fill_and_hold("energy", ha=1e3)
    assert np.max(np.abs(limit - iso)) < 1e-3 * np.max(iso)          # hA -> infinity: isothermal, k = 1
    assert abs(plant.S[0, L.S_TR] - 1.0) < 1e-6
    warm, plant = _fill_and_hold("energy", ha=0.15)
    adiabatic, adia_plant = _fill_and_hold("energy", ha=0.0)
    end = 249                                                           # last row of the fill
    assert iso[end] < warm[end] < adiabatic[end]                        # compression heats the air
    assert warm[end + 5] > warm[-1] + 1e3                               # the sealed finger loses pressure cooling
    g, s_, pr = plant.GP, plant.S[0], plant.P[0]
    v = pr[L.V0] + pr[L.DV_DTH] * s_[L.S_TH] + pr[L.DV_DP] * s_[L.S_P]
    assert warm[-1] == pytest.approx(g[L.G_PATM] * s_[L.S_M] / (v * g[L.G_RHO_A]) - g[L.G_PATM], rel=5e-3)
    assert warm[-1] < iso[-1]                  # back at the wall temperature, with less air than an isothermal fill
    assert adia_plant.S[0, L.S_TR] > 1.05                                # no heat transfer: it stays warm


def test_energy_law_sealed_chamber_follows_the_adiabat_without_heat_transfer():
    cfg = PlantConfig()
    cfg.channels, cfg.valve.kind = 1, "2/2"
    cfg.chamber.law, cfg.chamber.wall_heat_transfer = "energy", 0.0
    cfg.chamber.wall_compliance = 0.0
    plant = Plant(cfg)
    patm, m = plant.GP[L.G_PATM], plant.S[0, L.S_M]
    v0 = plant.P[0, L.V0]
    plant.S[0, L.S_OM] = -0.5 / 0.02                                     # finger swung straight -> volume shrinks
    for _ in range(20):
        plant.step(1e-3, [False], 0.0, [False])
    v1 = v0 + plant.P[0, L.DV_DTH] * plant.S[0, L.S_TH]
    assert plant.S[0, L.S_M] == m                                       # sealed
    assert plant.S[0, L.S_P] + patm == pytest.approx(patm * (v0 / v1) ** 1.4, rel=2e-3)


def test_per_channel_parameters_and_bad_lists():
    cfg = PlantConfig.from_dict({"channels": 2, "tube": {"length": [0.5, 1.5]},
                                 "sensor": {"offset": [0.04, 0.05]}, "valve": {"conductance": [1.8e-9, 0.9e-9]}})
    plant = Plant(cfg)
    assert plant.P[1, L.V0] > plant.P[0, L.V0] and plant.P[1, L.C_SUP] < plant.P[0, L.C_SUP]
    out = plant.step(1e-3, [False, False], 0.0)
    assert out.sensor_volts[1] - out.sensor_volts[0] == pytest.approx(0.05, abs=0.02)
    with pytest.raises(ValueError, match="2 values for 3 channels"):
        PlantConfig.from_dict({"channels": 3, "tube": {"length": [0.5, 1.5]}})
    with pytest.raises(ValueError, match="one value for the rig"):
        PlantConfig.from_dict({"channels": 2, "pump": {"free_flow": [1e-5, 2e-5]}})
    with pytest.raises(ValueError, match="supply.kind"):
        PlantConfig.from_dict({"supply": {"kind": "compressor"}})
    with pytest.raises(ValueError, match="chamber.law"):
        PlantConfig.from_dict({"chamber": {"law": "isothermal"}})
    with pytest.raises(ValueError, match="tube.length must be a number"):
        PlantConfig.from_dict({"tube": {"length": "long"}})


def test_replayed_exhaust_commands_hold_and_vent_a_2_2_pair():
    cfg = PlantConfig()
    cfg.channels, cfg.valve.kind = 1, "2/2"
    n = 1500
    t = np.arange(n) * 1e-3
    valves = np.zeros((n, 1), bool)
    valves[:300] = True                                       # fill 0.3 s
    exhaust = np.zeros((n, 1), bool)
    exhaust[1000:] = True                                     # hold sealed, then vent
    res = Plant(cfg).replay(t, valves, 1.0, exhaust)
    p = res["pressure"][:, 0]
    assert p[990] > 0.95 * p[310] > 10e3 and p[-1] < 0.05 * p[990]
    sealed = Plant(cfg).replay(t, valves, 1.0, np.zeros((n, 1), bool))["pressure"][:, 0]
    assert sealed[-1] > 0.95 * p[310]


def _held(cfg, duty, seconds=4.0, pwm_ticks=50):
    cfg = PlantConfig.from_dict({**cfg.to_dict(), "channels": 1})
    plant = Plant(cfg)
    on = int(round(duty * pwm_ticks))
    p = [plant.step(1e-3, [i % pwm_ticks < on], 1.0).pressure[0] for i in range(int(seconds * 1000))]
    return float(np.mean(p[-1500:]))


def test_regulated_rig_reaches_and_holds_the_paper_steps_where_the_pump_rig_cannot():
    from softgrip.emulator.rigs import plant_config, settings
    reg = plant_config("regulated")
    assert reg.supply.kind == "regulated" and reg.sensor.supply_sensor and settings("regulated")["supply_fitted"] == 1
    plant = Plant(PlantConfig.from_dict({**reg.to_dict(), "channels": 1}))
    t_reach = next(i for i in range(1000) if plant.step(1e-3, [True], 0.0).pressure[0] >= 0.45e6) * 1e-3
    assert t_reach < 0.1                                                # 0.5 MPa step: 90 % in ~32 ms
    assert _held(reg, 0.7) > 0.5e6 and 0.08e6 < _held(reg, 0.25) < 0.15e6   # 20 Hz PWM of a 3/2 valve
    assert _held(PlantConfig(), 0.95) < 0.3e6                           # the pump rig vents more than it pumps
    assert plant_config("hold-pair").valve.kind == "2/2"
