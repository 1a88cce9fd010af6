"""Pneumatics and the Plant API: rest state, mass conservation, pump/valve steady state, delays,
faults, effects, replay, TOML round trip, and the C kernel against the Python reference."""
import numpy as np
import pytest

from softgrip.plant import Override, Plant, PlantConfig
from softgrip.plant.config import RHO_ANR
from softgrip.plant.sensor import inverse

ON4 = [True, False, False, False]


def run(plant, seconds, valves, pump=1.0, dt=1e-3, exhaust=None):
    out = None
    for _ in range(int(round(seconds / dt))):
        out = plant.step(dt, valves, pump, exhaust)
    return out


def test_rest_state_reads_offset():
    plant = Plant()
    out = plant.step(1e-3, [False] * 4, 0.0)
    assert np.allclose(out.pressure, 0.0, atol=1.0) and np.allclose(out.angle, 0.0)
    assert np.allclose(out.sensor_volts, 0.2, atol=0.02) and np.isnan(out.supply_volts) and out.vcc == 5.0


def test_mass_conservation():
    plant = Plant()
    m0 = plant.air_mass()
    rng = np.random.default_rng(1)
    for _ in range(3000):
        plant.step(1e-3, rng.random(4) < 0.5, float(rng.random()))
    g = plant.state["global"]
    balance = m0 + g[1] - g[2]           # initial + pumped in - vented
    assert abs(plant.air_mass() - balance) < 1e-9 * max(m0, 1e-9) + 1e-12
    assert g[1] > 0 and g[2] > 0


def test_steady_state_matches_pump_valve_balance():
    cfg = PlantConfig()
    cfg.channels = 1
    plant = Plant(cfg)
    out = run(plant, 60.0, [True], 1.0, dt=5e-3)
    # Valve open, nothing leaks: the pump dead-heads and the chamber equals the supply at the pump's max.
    assert abs(out.supply_pressure - cfg.pump.max_pressure) < 0.01 * cfg.pump.max_pressure
    assert abs(out.pressure[0] - out.supply_pressure) < 500.0


def test_steady_state_with_leak_balances_pump_flow():
    cfg = PlantConfig()
    cfg.channels = 1
    cfg.chamber.leak_conductance = 0.02e-3 / 1e5
    plant = Plant(cfg)
    out = run(plant, 30.0, [True], 1.0, dt=2e-3)
    pa = cfg.p_atm
    ps = out.supply_pressure
    pump = RHO_ANR * cfg.pump.free_flow * (1 - ps / cfg.pump.max_pressure)
    pc = out.pressure[0] + pa
    r = pa / pc
    b = cfg.chamber.leak_critical_ratio
    phi = 1.0 if r <= b else np.sqrt(1 - ((r - b) / (1 - b)) ** 2)
    leak = cfg.chamber.leak_conductance * pc * RHO_ANR * phi
    assert abs(pump - leak) < 0.01 * pump
    assert out.pressure[0] < ps


def test_valve_delay_and_minimum_pulse():
    plant = Plant()
    run(plant, 0.5, [False] * 4, 1.0)                  # charge the supply, valves shut
    run(plant, 0.003, ON4, 1.0, dt=1e-3)               # 3 ms < 3.5 ms on-delay: never opens
    out = run(plant, 0.02, [False] * 4, 1.0)
    assert out.pressure[0] < 50.0
    run(plant, 0.003, ON4, 1.0, dt=1e-3)
    assert plant.step(1e-3, ON4, 1.0).pressure[0] > 50.0   # opens at 3.5 ms


def test_pressure_rises_and_vents_and_angle_follows():
    plant = Plant()
    out = run(plant, 1.0, ON4, 1.0)
    assert out.pressure[0] > 50e3 and out.angle[0] > 0.5 and np.all(out.pressure[1:] < 100)
    out = run(plant, 1.0, [False] * 4, 0.0)
    assert out.pressure[0] < 500 and abs(out.angle[0]) < 0.05


def test_sensor_transfer_and_adc():
    plant = Plant()
    out = run(plant, 1.0, ON4, 1.0)
    est = inverse(plant.config.sensor, out.sensor_volts[0])
    assert abs(est - out.pressure[0]) < 5e3


@pytest.mark.parametrize("name,kw,check", [
    ("sensor_open", {}, lambda o, r: o.sensor_volts[0] < 0.05),
    ("sensor_short", {}, lambda o, r: o.sensor_volts[0] == o.vcc),
    ("valve_stuck_shut", {}, lambda o, r: o.pressure[0] < 100),
    ("blocked_tube", {}, lambda o, r: o.pressure[0] < 100),
    ("pump_failure", {}, lambda o, r: o.pressure[0] < 100),
    ("leak", {"conductance": 0.05e-3 / 1e5}, lambda o, r: o.pressure[0] < 0.8 * r.pressure[0]),
    ("supply_sag", {"vcc": 4.5}, lambda o, r: o.vcc == 4.5 and o.sensor_volts[0] < r.sensor_volts[0]),
])
def test_faults(name, kw, check):
    ref = run(Plant(), 1.0, ON4, 1.0)
    plant = Plant()
    plant.inject_fault(name, channel=1, **kw)
    out = run(plant, 1.0, ON4, 1.0)
    assert check(out, ref)
    plant.clear_faults()
    assert plant.faults == []


def test_valve_stuck_open_fills_without_command():
    plant = Plant()
    plant.inject_fault("valve_stuck_open", channel=2)
    out = run(plant, 1.0, [False] * 4, 1.0)
    assert out.pressure[1] > 50e3 and out.pressure[0] < 100


def test_bad_fault_is_a_value_error():
    with pytest.raises(ValueError):
        Plant().inject_fault("gremlins")
    with pytest.raises(ValueError):
        Plant().inject_fault("leak", channel=9)


def test_effect_hooks_and_override():
    class HalfPump:
        def command(self, plant, dt, valves, pump, exhaust):
            return valves, pump * 0.0, exhaust

    class Offset:
        def output(self, plant, out):
            out.sensor_volts = out.sensor_volts + 1.0
            return out

    plant = Plant()
    plant.add_effect(HalfPump())
    plant.add_effect(Offset())
    out = run(plant, 0.5, ON4, 1.0)
    assert out.pressure[0] < 100 and out.sensor_volts[0] > 1.1
    slow = Plant()
    slow.add_effect(Override("tube.length", 5.0, channels=(1,)))
    fast = Plant()
    assert run(slow, 0.3, [True] * 4, 1.0).pressure[0] < run(fast, 0.3, [True] * 4, 1.0).pressure[0]


def test_2_2_pairs_hold_and_exhaust():
    cfg = PlantConfig()
    cfg.valve.kind = "2/2"
    plant = Plant(cfg)
    run(plant, 1.0, ON4, 1.0, exhaust=[False] * 4)
    held = run(plant, 0.5, [False] * 4, 0.0, exhaust=[False] * 4).pressure[0]
    assert held > 50e3
    assert run(plant, 1.0, [False] * 4, 0.0, exhaust=[True, False, False, False]).pressure[0] < 1e3


def test_replay_matches_stepping():
    t = np.arange(2000) * 1e-3
    rng = np.random.default_rng(3)
    valves = np.repeat(rng.random((40, 4)) < 0.5, 50, axis=0)
    pump = np.repeat(rng.random(40), 50)
    a, b = Plant(), Plant()
    res = a.replay(t, valves, pump)
    outs = [b.step(1e-3, valves[i], pump[i]) for i in range(len(t))]
    p = np.array([o.pressure for o in outs])
    assert np.allclose(res["pressure"], p, rtol=1e-12, atol=1e-9)
    assert res["sensor_volts"].shape == (2000, 4)


def test_c_kernel_matches_python_reference():
    c, py = Plant(kernel="c"), Plant(kernel="python")
    rng = np.random.default_rng(7)
    for _ in range(300):
        v, x, pump, dt = rng.random(4) < 0.5, rng.random(4) < 0.2, float(rng.random()), float(rng.uniform(2e-4, 3e-3))
        oc, op = c.step(dt, v, pump, x), py.step(dt, v, pump, x)
    assert np.allclose(c.S, py.S, rtol=1e-9, atol=1e-12)
    assert np.allclose(c.GS, py.GS, rtol=1e-9, atol=1e-15)
    assert np.allclose(oc.pressure, op.pressure, rtol=1e-9, atol=1e-6)


def test_thermal_and_laminar_leak_match_reference_and_neutral_is_nominal():
    cfg = PlantConfig()
    cfg.chamber.polytropic_index, cfg.chamber.fast_index, cfg.chamber.thermal_rate = 1.0, 1.4, 0.7
    cfg.chamber.laminar_leak = 3e-10
    c, py = Plant(cfg, kernel="c"), Plant(cfg, kernel="python")
    rng = np.random.default_rng(8)
    for _ in range(200):
        v, pump, dt = rng.random(4) < 0.5, float(rng.random()), float(rng.uniform(2e-4, 3e-3))
        oc, op = c.step(dt, v, pump), py.step(dt, v, pump)
    assert np.allclose(c.S, py.S, rtol=1e-9, atol=1e-9) and np.any(c.S[:, 11] != 0.0)
    neutral = PlantConfig()
    neutral.chamber.fast_index, neutral.chamber.thermal_rate = neutral.chamber.polytropic_index, 3.0
    a, b = Plant(), Plant(neutral)
    for _ in range(200):
        a.step(1e-3, ON4, 1.0)
        b.step(1e-3, ON4, 1.0)
    assert np.array_equal(a.S, b.S)                     # equal indices: no thermal state, whatever the rate


def test_thermal_relaxation_and_laminar_leak_physics():
    # 2/2 pair: fill quickly, then hold sealed; adiabatic overshoot relaxes towards the slow (isothermal) law
    cfg = PlantConfig()
    cfg.channels, cfg.valve.kind = 1, "2/2"
    cfg.chamber.polytropic_index, cfg.chamber.fast_index, cfg.chamber.thermal_rate = 1.0, 1.4, 2.0
    plant = Plant(cfg)
    run(plant, 0.3, [True], exhaust=[False])
    p_end_fill = plant.step(1e-3, [False], 0.0, [False]).pressure[0]
    p_late = run(plant, 3.0, [False], 0.0, exhaust=[False]).pressure[0]
    assert p_late < 0.9 * p_end_fill                    # cooled at constant mass
    m, v = plant.S[0, 0], plant.P[0, 12] + plant.P[0, 13] * plant.S[0, 1] + plant.P[0, 14] * plant.S[0, 10]
    iso = plant.GP[0] * m / (v * plant.GP[2]) - plant.GP[0]
    assert abs(p_late - iso) < 0.01 * iso               # back on the isothermal law
    # laminar leak: mass outflow = laminar x rho_ANR x gauge pressure
    cfg = PlantConfig()
    cfg.channels, cfg.valve.kind, cfg.chamber.laminar_leak = 1, "2/2", 2e-10
    plant = Plant(cfg)
    run(plant, 0.3, [True], exhaust=[False])
    run(plant, 0.01, [False], 0.0, exhaust=[False])      # past the valve's closing delay
    m0, p0 = plant.S[0, 0], plant.S[0, 10]
    plant.step(1e-3, [False], 0.0, [False])
    assert (m0 - plant.S[0, 0]) / 1e-3 == pytest.approx(2e-10 * RHO_ANR * p0, rel=0.02)


def test_toml_round_trip_and_material(tmp_path):
    cfg = PlantConfig()
    cfg.material = {"model": "mooney-rivlin", "c10": 90000.0, "c01": 20000.0}
    cfg.tube.length = 0.8
    path = tmp_path / "rig.toml"
    cfg.dump(path)
    back = PlantConfig.load(path)
    assert back == cfg
    Plant(back).step(1e-3, ON4, 1.0)
    path.write_text("[pump]\nbogus = 1\n")
    with pytest.raises(ValueError):
        PlantConfig.load(path)


def _mask(flags):
    return sum(1 << c for c, on in enumerate(flags) if on)


def test_hold_bits_then_read_is_step_and_the_c_sensors_match_the_python_reference():
    cfg = PlantConfig()
    cfg.sensor.supply_sensor = True
    c, bits, py = Plant(cfg, kernel="c"), Plant(cfg, kernel="c"), Plant(cfg, kernel="python")
    rng = np.random.default_rng(11)
    for i in range(300):
        v, x, pump, dt = rng.random(4) < 0.5, rng.random(4) < 0.2, float(rng.random()), float(rng.uniform(2e-4, 3e-3))
        oc, op = c.step(dt, v, pump, x), py.step(dt, v, pump, x)
        bits.hold_bits(dt, _mask(v), pump, _mask(x))
        ob = bits.read()
        for out in (ob, op):
            assert np.allclose(out.sensor_volts, oc.sensor_volts, rtol=1e-9, atol=1e-9)
            assert np.isclose(out.supply_volts, oc.supply_volts, rtol=1e-9, atol=1e-9)
            assert np.allclose(out.pressure, oc.pressure, rtol=1e-9, atol=1e-6) and out.time == pytest.approx(oc.time)
    assert np.array_equal(bits.S, c.S) and np.array_equal(bits.GS, c.GS)
    assert 0.2 < oc.supply_volts < 4.9 and np.all(oc.sensor_volts > 0.1)


class _ShutAll:
    def command(self, plant, dt, valves, pump, exhaust):
        return np.zeros_like(valves), pump, exhaust


class _CountSteps:
    def __init__(self):
        self.n = 0

    def state(self, plant, dt):
        self.n += 1


def test_hold_bits_honours_effects_even_when_the_list_is_edited_directly():
    plant = Plant()
    counter = _CountSteps()
    plant.effects.append(_ShutAll())             # no add_effect, no rebuild: still applied
    plant.effects.append(counter)
    for _ in range(50):
        plant.hold_bits(1e-3, 0b1111, 1.0)
    assert counter.n == 50 and np.all(plant.read().pressure < 1.0)
    plant.effects = []
    for _ in range(50):
        plant.hold_bits(1e-3, 0b1111, 1.0)
    assert counter.n == 50 and np.all(plant.read().pressure > 1e3)
