"""The mould generator: solid parts, the cavity is the finger of finger_solid, the parts fit, parameters move what
they should, and every printability problem is one line."""
import math
from dataclasses import replace

import numpy as np
import pytest
from manifold3d import Manifold

from softgrip.design.mould import MouldError, MouldOptions, build_mould, check_printable
from softgrip.design.mould.export import read_3mf, read_stl
from softgrip.design.mould.shapes import box, drafted_box, mesh_arrays, rod_z, solid_of, topology
from softgrip.design.mould.write import mould_files
from softgrip.plant.geometry import MM, final_design, initial_design
from softgrip.plant.solid import Box, finger_solid

NO_DRAFT = MouldOptions(draft_deg=0.0)


@pytest.fixture(scope="module")
def final():
    return build_mould(final_design())


def vol(m: Manifold) -> float:
    return m.volume()


def sym_diff(a: Manifold, b: Manifold) -> float:
    return (a - b).volume() + (b - a).volume()


# The finger's silicone built straight from finger_solid's boxes.
def finger_from_boxes(geom):
    s = finger_solid(geom)
    out = solid_of(s.outer)
    for b in s.cavities + s.grooves:
        out = out - solid_of(b)
    return out


@pytest.mark.parametrize("geom", [final_design(), initial_design()], ids=["final", "initial"])
def test_every_written_part_is_a_closed_oriented_solid(geom):
    mould = build_mould(geom)
    files = mould_files(mould, preview=False)
    for name, part in mould.parts.items():
        expected = part.solid.volume() * 1e9  # mm^3
        for reader, ext in ((read_stl, "stl"), (read_3mf, "3mf")):
            v, t = reader(files[f"{name}.{ext}"])
            top = topology(v, t)
            assert top.closed and top.oriented and top.shells == 1, (name, ext, top)
            assert top.volume == pytest.approx(expected, rel=1e-4), (name, ext)
            assert v[:, 2].min() == pytest.approx(0.0, abs=1e-3)  # on the print bed
    assert {"casting.md"} <= set(files)


def test_topology_sees_an_open_or_flipped_surface():
    v, t = mesh_arrays(box((0, 0, 0), (1, 1, 1)))
    assert topology(v, t).solid
    assert not topology(v, t[1:]).closed
    assert topology(v, t[:, ::-1]).volume < 0
    flipped_one = t.copy()
    flipped_one[0] = flipped_one[0, ::-1]
    assert not topology(v, flipped_one).oriented


@pytest.mark.parametrize("geom", [final_design(), initial_design()], ids=["final", "initial"])
def test_casting_cavity_is_the_finger_silicone(geom):
    silicone = finger_solid(geom).silicone_volume
    mould = build_mould(geom)
    assert mould.casting_volume() == pytest.approx(silicone, rel=0.01)
    exact = build_mould(geom, NO_DRAFT)
    socket_outside_passage = exact.socket_solid - exact.passage_solid()
    assert exact.casting_volume() == pytest.approx(silicone - socket_outside_passage.volume(), rel=1e-9)
    # Without draft the cast finger is finger_solid's silicone box for box, less the tube socket.
    cast = exact.body_cavity() + exact.base_cavity()
    assert sym_diff(cast, finger_from_boxes(geom) - exact.socket_solid) < 1e-9 * silicone
    assert exact.base_cavity().volume() == pytest.approx(geom.length * geom.width * geom.bottom, rel=1e-12)


@pytest.mark.parametrize("opts", [NO_DRAFT, MouldOptions()], ids=["no draft", "1 deg draft"])
def test_cores_are_the_airbags_and_the_passage(opts):
    g = final_design()
    mould = build_mould(g, opts)
    s = mould.finger
    expected = g.n_airbags * g.airbag_length * g.airbag_width * g.airbag_depth + sum(b.volume for b in s.passage)
    # The port pin stands in for the passage rib where the tube socket meets it.
    cores = mould.cores().volume() + (mould.socket_solid ^ mould.passage_solid()).volume()
    assert cores == pytest.approx(expected, rel=1e-9 if opts.draft_deg == 0 else 5e-3)
    # Drafted or not, each airbag core has the a x b section at mid-depth.
    section = mould.cores().slice(g.bottom + g.airbag_depth / 2).area()
    assert section == pytest.approx(g.n_airbags * g.airbag_width * g.airbag_length, rel=1e-9)
    assert len(mould.cores().slice(g.bottom + g.airbag_depth / 2).to_polygons()) == g.n_airbags


def test_draft_leans_the_cores_so_they_pull_out(final):
    g, slope = final.geometry, math.tan(math.radians(final.options.draft_deg))
    cores = final.cores()
    root = cores.slice(g.bottom + g.passage_side + 0.1 * MM).area()
    tip = cores.slice(g.bottom + g.airbag_depth - 0.1 * MM).area()
    assert root > tip  # wider where they leave the silicone
    assert tip == pytest.approx(g.n_airbags * g.airbag_length * (g.airbag_width - 2 * slope * (g.airbag_depth / 2 - 0.1 * MM)),
                                rel=1e-6)


def test_parts_of_the_final_design_fit_together(final):
    p = {k: v.solid for k, v in final.parts.items()}
    g, o = final.geometry, final.options
    tol = 1e-12  # m^3 (0.001 mm^3)
    for a, b in (("body_mould", "core_lid"), ("body_mould", "port_pin"), ("core_lid", "port_pin")):
        assert (p[a] ^ p[b]).volume() < tol, (a, b)
    # The lid closes the body mould: they touch over the rim (no gap between them, no overlap).
    rim = box((-o.rim, -g.width / 2 - o.rim, g.bottom - 1e-6), (g.length + o.rim, g.width / 2 + o.rim, g.bottom + 1e-6))
    assert (p["body_mould"] ^ rim).volume() > 0 and (p["core_lid"] ^ rim).volume() > 0
    # The cast body sits in the tray's guide wall without overlapping it; the base layer fills the tray floor.
    assert (final.body_cavity() ^ p["tray"]).volume() < tol
    # Keys: each key pin lies in a socket of the body mould, and the socket hole is centred on the key.
    section = p["body_mould"].slice(g.bottom + o.key_h / 2)
    holes = [np.asarray(c) for c in section.to_polygons() if _area(np.asarray(c)) < 0]
    centres = [c.mean(axis=0) for c in holes if abs(_area(c)) < (o.key_d * 1.5) ** 2]
    for x, y in final.keys:
        assert min(np.hypot(*(c - (x, y))) for c in centres) < 1e-6
        pin = rod_z(g.bottom, g.bottom + o.key_h, o.key_d, x, y)
        assert (pin - p["core_lid"]).volume() < tol  # the lid carries the key
        assert (pin ^ p["body_mould"]).volume() < tol  # the socket takes it
    # Bolt holes line up through lid and body mould.
    for x, y in final.bolts:
        bolt = rod_z(g.bottom - o.shell - MM, g.height + o.shell + MM, o.bolt_d * 0.95, x, y)
        assert (bolt ^ p["body_mould"]).volume() < tol and (bolt ^ p["core_lid"]).volume() < tol
    # Pour and vent holes open into the cavity, clear of every core.
    lid_only = p["core_lid"]
    for x, y, d in final.vents + [final.pour]:
        hole = rod_z(g.bottom - o.shell - MM, g.bottom + g.airbag_depth, d * 0.95, x, y)
        assert (hole ^ lid_only).volume() < tol


def _area(c):
    x, y = c[:, 0], c[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def test_changing_the_pitch_moves_only_what_it_should():
    g1 = final_design()
    dx = 1.5 * MM
    g2 = replace(g1, pitch=g1.pitch + dx)
    m1, m2 = build_mould(g1), build_mould(g2)
    n = g1.n_airbags
    tol = 1e-12
    big = 1.0

    def slab(x0, x1, shift=0.0):
        return box((x0 + shift, -big, -big), (x1 + shift, big, big))

    for name in ("core_lid", "body_mould", "port_pin", "tray"):
        a, b = m1.parts[name].solid, m2.parts[name].solid
        # The inlet end (port pin, socket, first half of the inlet end) stays where it is.
        inlet = slab(-big, g1.end_length / 2)
        assert sym_diff(a ^ inlet, b ^ inlet) < tol, name
        # The tip end moves with the last airbag, unchanged.
        tip = slab(g1.length - g1.end_length / 2, big)
        assert sym_diff((a ^ tip).translate(((n - 1) * dx, 0, 0)), b ^ tip.translate(((n - 1) * dx, 0, 0))) < tol, name
    # Airbag core k moves by k dx and keeps its shape; so does its groove rib, by (k + 1/2) dx.
    for k, core in enumerate(m1.finger.airbags):
        s = slab(core.lo[0] - 0.2 * MM, core.hi[0] + 0.2 * MM)
        a = (m1.cores() ^ s).translate((k * dx, 0, 0))
        b = m2.cores() ^ s.translate((k * dx, 0, 0))
        assert a.volume() > 0 and sym_diff(a, b) < tol, k
    for k, groove in enumerate(m1.finger.grooves):
        s = slab(groove.lo[0] - 0.2 * MM, groove.hi[0] + 0.2 * MM)
        a = (m1.parts["body_mould"].solid ^ s).translate(((k + 0.5) * dx, 0, 0))
        b = m2.parts["body_mould"].solid ^ s.translate(((k + 0.5) * dx, 0, 0))
        assert sym_diff(a, b) < tol, k
    # The finger, the mould and the silicone grow by the added passage length and walls, nothing else.
    assert m2.geometry.length == pytest.approx(g1.length + (n - 1) * dx)
    grown = g1.width * g1.height - g1.passage_area  # a longer wall between airbags, with its passage
    assert m2.finger.silicone_volume - m1.finger.silicone_volume == pytest.approx((n - 1) * dx * grown, rel=1e-9)
    assert m2.casting_volume() - m1.casting_volume() == pytest.approx((n - 1) * dx * grown, rel=1e-4)


def _error(geom=None, **opts):
    with pytest.raises(MouldError) as exc:
        build_mould(geom or final_design(), MouldOptions(**opts))
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_bad_designs_and_options_are_one_line_errors():
    g = final_design()
    assert "airbag width a 12.00 mm must be smaller than the pitch x 12.00 mm" in _error(replace(g, airbag_width=12 * MM))
    assert "airbag length b 20.00 mm must be smaller than the width W 20.00 mm" in _error(replace(g, airbag_length=20 * MM))
    assert "impossible design" in _error(replace(g, airbag_depth=12 * MM))  # no top face left
    msg = _error(replace(g, groove_width=0.3 * MM, pitch=9.3 * MM))
    assert "narrower than the nozzle" in msg
    assert "sidewall" in _error(replace(g, airbag_length=19.0 * MM))  # 0.5 mm sidewalls
    assert "thinner than the minimum wall 2.50 mm" in _error(min_wall=2.5 * MM)
    assert "airbag core tip" in _error(replace(g, airbag_width=1.5 * MM), draft_deg=5.0)
    build_mould(replace(g, airbag_width=1.5 * MM))  # the same core with the default draft prints
    assert "negative draft" in _error(draft_deg=-1.0)
    assert "beside the tube socket" in _error(tube_od=19 * MM)
    assert "density must be positive" in _error(density=0.0)


def test_a_cavity_no_core_can_leave_is_an_undercut():
    s = finger_solid(final_design())
    g = s.geometry
    p = s.passage[1]
    floating = Box((p.lo[0], p.lo[1], g.bottom + 1 * MM), (p.hi[0], p.hi[1], g.bottom + 1 * MM + g.passage_side))
    bad = replace(s, passage=s.passage[:1] + (floating,) + s.passage[2:])
    with pytest.raises(MouldError, match="air passage segment 2 starts 1.00 mm above the open face.*undercut"):
        check_printable(bad, MouldOptions())
    q = s.grooves[0]
    blind = Box(q.lo, (q.hi[0], q.hi[1], g.height - 1 * MM))
    with pytest.raises(MouldError, match="groove 1 does not open on the top face"):
        check_printable(replace(s, grooves=(blind,) + s.grooves[1:]), MouldOptions())
    check_printable(s, MouldOptions())  # the real solid passes


@pytest.mark.parametrize("changes", [dict(n_airbags=1), dict(n_airbags=2),
                                     dict(width=22 * MM, pitch=14 * MM, airbag_width=5 * MM),
                                     dict(passage_area=9 * MM * MM, groove_depth=6 * MM),
                                     dict(height=20 * MM, airbag_depth=15 * MM, groove_depth=12 * MM)],
                         ids=["n1", "n2", "wide", "big passage", "deep"])
def test_other_designs_give_solid_parts_and_the_finger(changes):
    g = replace(final_design(), **changes)
    mould = build_mould(g)
    for part in mould.parts.values():
        assert topology(*mesh_arrays(part.printed())).solid, part.name
    socket = (mould.socket_solid - mould.passage_solid()).volume()
    assert mould.casting_volume() + socket == pytest.approx(finger_solid(g).silicone_volume, rel=2e-3)


def test_the_built_cores_and_ribs_release_along_their_pull(final):
    g = final.geometry
    # Cores leave through the open face (-z): no section of a core higher up reaches past the section below it.
    cores = final.cores()
    zs = np.linspace(g.bottom + 0.01 * MM, g.bottom + g.airbag_depth - 0.01 * MM, 12)
    for lo, hi in zip(zs[:-1], zs[1:]):
        assert (cores.slice(hi) - cores.slice(lo)).area() < 1e-12
    # The cast body leaves the body mould through the open face (-z): inside the cavity window the mould's
    # section (the groove ribs) only shrinks downwards.
    window = box((0.0, -g.width / 2, g.bottom), (g.length, g.width / 2, g.height))
    inside = final.parts["body_mould"].solid ^ window
    zs = np.linspace(g.height - 0.01 * MM, g.height - g.groove_depth + 0.01 * MM, 10)
    for upper, lower in zip(zs[:-1], zs[1:]):
        assert (inside.slice(lower) - inside.slice(upper)).area() < 1e-12
    # A core built the wrong way round (widest at its tip) would not pass.
    wrong = drafted_box(final.finger.airbags[0], 0.02, root_low=False)
    assert (wrong.slice(g.bottom + g.airbag_depth - 1 * MM) - wrong.slice(g.bottom + 1 * MM)).area() > 0
