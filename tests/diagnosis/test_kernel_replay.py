"""The diagnosis's direct call of the plant kernel's batch entry gives what Plant.replay gives, to the last bit."""
import numpy as np
import pytest

from tooling import require_tool

from softgrip.diagnosis import simulate
from softgrip.diagnosis.kernel_replay import direct_ok
from softgrip.diagnosis.logdata import load
from softgrip.diagnosis.simulate import Simulator
from softgrip.diagnosis.synth.cases import draw_case, write_case
from softgrip.plant import PlantConfig


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    require_tool("gcc", "gcc")
    fit, _ = write_case(draw_case("leak", 5), tmp_path_factory.mktemp("leak"), fit_seconds=12.0, hold_seconds=6.0)
    return Simulator(load(fit), PlantConfig(), substep=0.5e-3)


# Runs the simulator once through the direct path and once through Plant.replay.
def _both(sim, monkeypatch, *args):
    direct = sim.run(*args)
    with monkeypatch.context() as m:
        m.setattr(simulate, "direct_ok", lambda plant: False)
        ref = sim.run(*args)
    return direct, ref


@pytest.mark.parametrize("edits", [
    ({}, {}, None, None),
    ({}, {"chamber.leak_conductance": [2e-10, 0.0]}, None, None),
    ({"pump.free_flow": 3e-5, "pump.max_pressure": 3e5}, {}, 5000, None),
    ({}, {"valve.delay_on": [0.01, 0.004]}, None, 0.25e-3),
])
def test_direct_replay_equals_plant_replay(sim, monkeypatch, edits):
    ge, ce, n, sub = edits
    n_ch = sim.log.channels
    ce = {p: np.resize(np.asarray(v, dtype=float), n_ch) for p, v in ce.items()}
    sim.set_phase(np.arange(n_ch) * 3 + 1)
    sim.supply0 = 2e4
    assert direct_ok(sim.plant)
    direct, ref = _both(sim, monkeypatch, ge, ce, n, sub)
    assert direct["n_ticks"] == ref["n_ticks"]
    for key in ("reading", "angle", "supply"):
        assert np.array_equal(direct[key], ref[key]), key


def test_faults_and_noise_take_plant_replay(sim):
    from softgrip.plant import Plant
    cfg = PlantConfig()
    cfg.sensor.noise = 1e-3
    assert not direct_ok(Plant(cfg))
    plant = Plant(PlantConfig())
    plant.inject_fault("leak", channel=1)
    assert not direct_ok(plant)
