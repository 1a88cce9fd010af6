"""`softgrip design fea`, `design sweep --fea`, `design table --fea`: the finite-element finger at the
command line (lengths in mm)."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from ..errors import SoftgripError
from .design_flags import add_design_flags, checked_design_from_args, design_pressure

MM = 1e-3


def add_fe_options(p, mesh_default=None) -> None:
    """Adds the FE options shared by fea, sweep --fea and table --fea (--mesh in mm, --kappa-ratio, --law)."""
    p.add_argument("--mesh", type=float, default=mesh_default, help="FE element size in mm (default: 2 for one "
                   "design, 3 for studies)")
    p.add_argument("--kappa-ratio", type=float, default=None, help="bulk/shear modulus ratio of the FE (default 1000)")
    p.add_argument("--law", default=None, help="material law as JSON or a JSON file, e.g. "
                   "'{\"model\": \"yeoh\", \"c10\": 1.1e5, \"c20\": 2e3, \"c30\": 0}' (default: the paper's Neo-Hookean)")
    p.add_argument("--cache", default=None, help="FE results cache directory (default ~/.cache/softgrip/fea)")


def register_fea(sub) -> None:
    """Adds the `design fea` action and its options to the `design` command's subparsers."""
    fe = sub.add_parser("fea", help="finite-element analysis of one design: angle, contact, volume, blocked force")
    add_design_flags(fe)
    fe.add_argument("--pressure", default="70kPa", help="chamber pressure (default 70kPa)")
    fe.add_argument("--png", default=None, help="write the deformed side view to this PNG")
    fe.add_argument("--vtu", default=None, help="write the deformed finger (displacement field) to this VTU")
    fe.add_argument("--no-blocked", action="store_true", help="skip the tip blocked-force analysis")
    fe.add_argument("--stop-at-contact", action="store_true", help="end the load path at the first self-contact")
    fe.add_argument("--json", action="store_true", help="print JSON")
    add_fe_options(fe, mesh_default=2.0)
    fe.set_defaults(func=_fea)


def law_of(text):
    """The material law of a --law option (a JSON file or text in the config form, moduli in Pa), checked for the FE;
    the paper's silicone when None.
    """
    from ..material.laws import law_from_dict, paper_silicone
    if text is None:
        return paper_silicone()
    from ..design.fea.runner import check_law
    try:
        d = json.loads(Path(text).read_text()) if Path(text).is_file() else json.loads(text)
        law = law_from_dict(d)
        check_law(law)
        return law
    except (json.JSONDecodeError, ValueError, TypeError, AttributeError) as exc:
        raise SoftgripError(f"bad --law: {exc}") from None


def fe_settings(args, study=False) -> dict:
    """The FE settings of the options: element size h (m, from --mesh in mm), kappa ratio and law."""
    from ..design.fea import COARSE_H, DEFAULT_H, DEFAULT_KAPPA_RATIO
    h = (args.mesh * MM) if args.mesh is not None else (COARSE_H if study else DEFAULT_H)
    kr = args.kappa_ratio if args.kappa_ratio is not None else DEFAULT_KAPPA_RATIO
    if not h > 0 or not kr > 0:
        raise SoftgripError("--mesh and --kappa-ratio must be positive")
    return {"h": h, "kappa_ratio": kr, "law": law_of(args.law)}


def _progress_line(text):
    print(text, file=sys.stderr, flush=True)


# Handler of `design fea`.
def _fea(args) -> int:
    from ..design.fea import ConvergenceError, FEInputError, analyse
    from ..design.fea.output import write_png, write_vtu
    geom = checked_design_from_args(args)
    p = design_pressure(args.pressure)
    s = fe_settings(args)
    try:
        res, fe, u = analyse(geom, p, s["law"], h=s["h"], kappa_ratio=s["kappa_ratio"], blocked=not args.no_blocked,
                             stop_at_contact=args.stop_at_contact,
                             progress=None if args.json else lambda q, a: _progress_line(f"  {q / 1e3:6.1f} kPa  {a:7.1f} deg"))
    except FEInputError as exc:
        raise SoftgripError(f"FE model: {exc}") from None
    except ConvergenceError as exc:
        raise SoftgripError(f"FE did not converge: {exc}") from None
    title = f"{args.base} design at {res.pressure[-1] / 1e3:g} kPa: {res.angle:.1f} deg"
    try:
        if args.png:
            write_png(args.png, fe, u, title)
        if args.vtu:
            write_vtu(args.vtu, fe, u)
    except OSError as exc:
        raise SoftgripError(f"cannot write output: {exc}") from None
    out = res.as_dict()
    out.update({"angle_deg_final": res.angle, "length_mm": geom.length / MM})
    if args.json:
        print(json.dumps(out, default=lambda o: None if isinstance(o, float) and not math.isfinite(o) else o))
        return 0
    dvdp = res.compliance()[-1]
    print(f"design: W {geom.width/MM:g}  b {geom.airbag_length/MM:g}  a {geom.airbag_width/MM:g}  H {geom.airbag_depth/MM:g}  "
          f"n {geom.n_airbags}  x {geom.pitch/MM:g}  L {geom.length/MM:g} mm")
    print(f"FE: {res.elements} hexahedra, {res.dofs} dofs, element size {s['h']/MM:g} mm, {len(res.pressure) - 1} load steps, "
          f"{res.seconds:.1f} s")
    print(f"at {res.pressure[-1]/1e3:g} kPa: bending angle {res.angle:.1f} deg")
    print(f"chamber volume {res.volume[0]*1e9:.0f} -> {res.volume[-1]*1e9:.0f} mm^3, dV/dp {dvdp*1e9*1e3:.3f} mm^3/kPa")
    if res.contact_pressure is None:
        print("self-contact: none up to this pressure")
    else:
        print(f"self-contact: {res.contact_kind} from {res.contact_pressure/1e3:.1f} kPa (angle {res.contact_angle_deg:.1f} deg)"
              + ("; the load path stops there" if res.stopped_at_contact else "; beyond it the FE detects, "
                 "does not enforce, contact"))
    if res.limit_pressure is not None:
        print(f"pressure maximum (ballooning limit point) {res.limit_pressure/1e3:.1f} kPa at {res.limit_angle_deg:.1f} deg: "
              "past it the path is volume-controlled; a pressure-regulated finger snaps there")
    if res.end:
        print(f"path ends: {res.end}")
    if res.blocked_force is not None:
        print(f"tip blocked force {res.blocked_force:.3f} N")
    return 0


def fea_sweep(args, designs, p) -> list:
    """`design sweep --fea`: the sweep's designs through the cached FE runner; returns their results."""
    from ..design.fea import FEJobError, run_designs
    from ..design.fea.cache import Cache
    s = fe_settings(args, study=True)
    try:
        res = run_designs(designs, p, law=s["law"], h=s["h"], kappa_ratio=s["kappa_ratio"], options={"blocked": False},
                          scheduler=args.scheduler, workers=args.workers, cache=Cache(args.cache),
                          progress=lambda d, n, r: _progress_line(f"  FE {d}/{n} designs done"))
    except FEJobError as exc:
        raise SoftgripError(f"FE sweep: {exc}") from None
    except OSError as exc:
        raise SoftgripError(f"FE sweep: cannot reach the scheduler or the cache ({exc})") from None
    return res


def fea_table_cli(args) -> int:
    """`design table --fea`: the FE against the paper's FEA table; args: the parsed command line; returns the exit
    status.
    """
    from ..design.fea import FEJobError
    from ..design.fea.cache import Cache
    from ..design.fea_table import fea_table
    s = fe_settings(args, study=True)
    try:
        t = fea_table(h=s["h"], scheduler=args.scheduler, workers=args.workers, cache=Cache(args.cache), law=s["law"],
                      progress=lambda d, n, r: _progress_line(f"  FE {d}/{n} designs done"))
    except FEJobError as exc:
        raise SoftgripError(f"FE study: {exc}") from None
    if args.json:
        print(json.dumps(t))
        return 0
    print(f"FE vs seed FEA (0.07 MPa, initial design of 2.1), element size {t['h']/MM:g} mm; one global factor "
          f"k = {t['factor']:.4f} fitted on the initial design alone (raw FE {t['fe_initial_deg']:.1f} deg)")
    print(f"{'table':>5} {'param':>5} {'value':>6} {'paper':>8} {'FE raw':>8} {'FE':>8} {'error':>7}  self-contact")
    for r in t["rows"]:
        paper = "pred." if r["paper_deg"] is None else f"{r['paper_deg']:.1f}"
        err = "" if r["error_deg"] is None else f"{r['error_deg']:+.1f}"
        contact = "" if r["contact_kpa"] is None else f"{r['contact_kind']} from {r['contact_kpa']:.1f} kPa"
        print(f"{r['table']:>5} {r['param']:>5} {r['value']:>6g} {paper:>8} {r['fe_raw_deg']:>8.1f} {r['fe_deg']:>8.1f} {err:>7}  {contact}")
    print(f"mean absolute error {t['mae_deg']:.2f} deg over the given tables (max {t['max_error_deg']:.1f} deg)")
    print("spans (last - first value): " + ", ".join(f"{p} {v:+.1f}" + ("" if t["trend_signs_ok"][p] else " (WRONG SIGN)")
                                                   for p, v in t["spans_deg"].items()))
    return 0
