"""The finite-element finger: mesh from the one solid, consistent tangent, load path outputs, the p/mu
scaling of hyperelasticity, bad input, and the cached local / Dask runner."""
import json
import subprocess
import sys

import numpy as np
import pytest

from softgrip.design.fea import Cache, FEInputError, FEJobError, analyse, run_designs
from softgrip.design.fea.mesh import finger_mesh
from softgrip.design.fea.solver import FingerFE
from softgrip.material.laws import NeoHookean, paper_silicone
from softgrip.plant.geometry import MM, final_design, initial_design
from softgrip.plant.solid import finger_solid

SMALL = final_design().with_(n_airbags=2)      # 43 mm, two airbags: the quick test finger
H = 4 * MM


def sg(*args, env=None):
    return subprocess.run([sys.executable, "-m", "softgrip", *args], capture_output=True, text=True, env=env)


@pytest.mark.parametrize("geom", [initial_design(), final_design()])
def test_mesh_volumes_match_the_solid(geom):
    solid = finger_solid(geom)
    mesh = finger_mesh(solid, 3 * MM)
    fe = FingerFE(mesh, paper_silicone())
    assert 2 * fe.vol0.sum() == pytest.approx(solid.silicone_volume, rel=1e-9)
    _, _, cavity, _, _ = fe.residual(np.zeros(fe.ndof), 0.0, np.zeros(len(mesh.cells)), tangent=False)
    assert 2 * cavity == pytest.approx(solid.cavity_volume, rel=1e-9)
    for axis in range(3):                        # every box face is a grid line
        planes = solid.planes(axis)
        grid = (mesh.xs, mesh.ys, mesh.zs)[axis]
        assert all(np.min(abs(grid - c)) < 1e-12 for c in planes if c >= 0)
    assert np.diff(mesh.xs).max() <= 3 * MM + 1e-12


def test_tangent_is_the_derivative_of_the_residual():
    mesh = finger_mesh(finger_solid(SMALL), H)
    fe = FingerFE(mesh, paper_silicone(), 50.0)
    rng = np.random.default_rng(1)
    free = ~fe.fixed
    u = rng.normal(size=fe.ndof) * 1e-4 * free
    pe = None                 # element pressures on their constraint, kappa (theta - 1): the condensed energy
    d = rng.normal(size=fe.ndof) * 1e-7 * free
    r, K, _, _, _ = fe.residual(u, 20e3, pe)
    rp, _, vp, _, _ = fe.residual(u + d, 20e3, pe, tangent=False)
    rm, _, vm, _, _ = fe.residual(u - d, 20e3, pe, tangent=False)
    assert np.linalg.norm((rp - rm) / 2 - K @ d) <= 1e-6 * np.linalg.norm(K @ d)
    # the pressure load is conservative: its work on d is p dV
    r0, _, _, _, _ = fe.residual(u, 0.0, pe, tangent=False)
    assert -(r - r0)[free] @ d[free] == pytest.approx(20e3 * (vp - vm) / 2, rel=1e-5)


def test_load_path_outputs_and_p_over_mu_scaling():
    law = paper_silicone()
    res, fe, u = analyse(SMALL, 20e3, law, h=H)
    assert res.angle > 1.0
    assert np.all(np.diff(res.angle_deg) > 0) and np.all(np.diff(res.volume) > 0)
    assert all(c > 0 for c in res.compliance())
    assert res.blocked_force > 0
    assert res.contact_pressure is None
    # hyperelastic statics depend on p / mu only: twice as stiff at twice the pressure bends the same
    stiff = NeoHookean(c10=2 * law.c10)
    twice, _, _ = analyse(SMALL, 40e3, stiff, h=H, blocked=False)
    assert twice.angle == pytest.approx(res.angle, rel=1e-3)
    assert twice.volume[-1] == pytest.approx(res.volume[-1], rel=1e-3)


def test_cli_fea_writes_png_and_vtu(tmp_path):
    import meshio
    png, vtu = tmp_path / "f.png", tmp_path / "f.vtu"
    r = sg("design", "fea", "--n", "2", "--pressure", "10kPa", "--mesh", "4", "--png", str(png), "--vtu", str(vtu),
           "--no-blocked", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["angle_deg_final"] > 0 and out["dV_dp"][-1] > 0
    assert png.stat().st_size > 1000
    m = meshio.read(vtu)
    assert m.point_data["displacement"].shape == m.points.shape


@pytest.mark.parametrize("flags, words", [
    (["--a", "12", "--x", "12"], "impossible design"),
    (["--W", "-20"], "impossible design"),
    (["--W", "14.4"], "wall thinner than the mesh resolves"),
    (["--law", '{"model": "neo-hookean", "c10": -1e5}'], "unstable"),
])
def test_bad_input_is_one_line_and_non_zero(flags, words, tmp_path):
    r = sg("design", "fea", "--n", "2", "--mesh", "4", "--pressure", "10kPa", "--cache", str(tmp_path), *flags)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], r.stderr
    assert not any(tmp_path.iterdir())


def test_failed_study_caches_nothing(tmp_path):
    bad = NeoHookean(c10=-1e5)
    with pytest.raises(FEJobError):
        run_designs([SMALL], 10e3, law=bad, h=H, cache=Cache(tmp_path), workers=1)
    assert not any(tmp_path.iterdir())
    with pytest.raises(FEInputError):
        analyse(SMALL.with_(width=14.4 * MM), 10e3, h=H)


def test_dask_cluster_runs_and_the_cache_resumes(tmp_path):
    from distributed import LocalCluster
    designs = [SMALL, SMALL.with_(airbag_depth=8 * MM)]
    cache = Cache(tmp_path)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        first = run_designs(designs, 5e3, h=H, options={"blocked": False}, scheduler=cluster.scheduler_address,
                            cache=cache)
    assert len(list(tmp_path.glob("*.json"))) == 2
    assert first[1].angle < first[0].angle            # shallower airbags bend less
    seen = []
    again = run_designs(designs, 5e3, h=H, options={"blocked": False}, cache=cache, workers=1,
                        progress=lambda done, n, r: seen.append(done))
    assert seen == [2] and [r.angle for r in again] == [r.angle for r in first]


def test_volume_control_meets_the_pressure_path():
    """The cavity volume as the load, the pressure an unknown: at the volume of a pressure-controlled
    state it finds that state's pressure and shape again; the auto path ends at the target pressure."""
    res, fe, u = analyse(SMALL, 20e3, h=H, blocked=False)
    assert res.end == "target pressure" and res.volume_control_from is None
    v = res.volume[-1] / 2.0
    pe = np.zeros(len(fe.mesh.cells))
    w, _, p, _ = fe.newton_volume(np.zeros(fe.ndof), pe, 0.5 * 20e3, v)
    assert p == pytest.approx(20e3, rel=1e-4)
    assert np.max(np.abs(w - u)) <= 1e-3 * np.max(np.abs(u))
    vres, _, _ = analyse(SMALL, 20e3, h=H, blocked=False, control="volume")
    assert vres.end == "target pressure" and vres.pressure[-1] == pytest.approx(20e3, rel=1e-5)
    assert vres.angle == pytest.approx(res.angle, abs=0.05)
    with pytest.raises(FEInputError):
        analyse(SMALL, 20e3, h=H, control="arc")


def test_past_the_pressure_maximum_the_volume_path_falls_to_contact():
    """The two-airbag finger balloons: the pressure has a maximum (dV/dp grows without bound before it, no
    element inverted), pressure stepping stops there, volume control follows the falling branch until the
    groove walls touch."""
    res, fe, u = analyse(SMALL, 500e3, h=H, blocked=False)
    assert res.limit_pressure is not None and 100e3 < res.limit_pressure < 250e3
    assert res.volume_control_from == pytest.approx(res.limit_pressure, rel=0.01)
    i = res.pressure.index(res.limit_pressure)
    dvdp = np.diff(res.volume[:i]) / np.diff(res.pressure[:i])
    assert dvdp[-1] > 10 * dvdp[0]
    assert np.all(np.diff(res.volume[i:]) > 0) and res.pressure[-1] < 0.9 * res.limit_pressure
    assert res.end == "self-contact" and res.contact_kind == "groove walls"
    assert res.contact_angle_deg > res.limit_angle_deg
    assert fe.min_jacobian(u) > 0
    assert res.blocked_force is None
