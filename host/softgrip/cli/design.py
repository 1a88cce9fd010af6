"""`softgrip design predict|sweep|table`: the reduced-order finger model at the command line (lengths in mm)."""
from __future__ import annotations

import json

from ..errors import SoftgripError
from .design_fea import add_fe_options, fea_sweep, fea_table_cli, register_fea

from .design_flags import add_design_flags, checked_design_from_args, design_pressure


def register(subparsers) -> None:
    """Adds the `design` command and its actions (predict, sweep, table, mould, fea) to the subparsers."""
    p = subparsers.add_parser("design", help="finger design model: predict, sweep, compare with the paper")
    sub = p.add_subparsers(dest="design_command", metavar="ACTION")
    pr = sub.add_parser("predict", help="bending angle, blocked force and grasp of one design")
    add_design_flags(pr)
    pr.add_argument("--pressure", default="70kPa", help="chamber pressure (default 70kPa)")
    pr.add_argument("--mass", default=None, help="object mass to check the grasp for, e.g. 300g")
    pr.add_argument("--fingers", type=int, default=4, help="fingers in the grasp (default 4)")
    pr.add_argument("--friction", type=float, default=0.8, help="contact friction coefficient (default 0.8)")
    pr.add_argument("--json", action="store_true", help="print JSON")
    pr.set_defaults(func=_predict)
    sw = sub.add_parser("sweep", help="vary one parameter about a base design (the paper's table layout)")
    sw.add_argument("param", help="W, b, a, H, n or x (lengths in mm)")
    sw.add_argument("values", nargs="+", type=float, help="values of the parameter")
    sw.add_argument("--pressure", default="70kPa", help="chamber pressure (default 70kPa)")
    sw.add_argument("--base", default="initial", help="initial (seed 2.1, default) or final (seed 2.3)")
    sw.add_argument("--json", action="store_true", help="print JSON: each value and angle in degrees")
    sw.add_argument("--plot", default=None, help="write a PNG plot of the sweep to this path")
    _add_scale_out(sw)
    sw.set_defaults(func=_sweep)
    tb = sub.add_parser("table", help="the model beside the paper's Tables 1, 2, 4, 5, with errors")
    tb.add_argument("--json", action="store_true", help="print JSON")
    _add_scale_out(tb)
    tb.set_defaults(func=_table)
    from .mould import add_mould_action
    add_mould_action(sub)
    register_fea(sub)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


# --fea and its scale-out options (sweep, table).
def _add_scale_out(p) -> None:
    p.add_argument("--fea", action="store_true", help="use the finite-element model (cached per design)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address, e.g. tcp://HOST:8786 (default: local processes)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: one per core)")
    add_fe_options(p)


def _base(name):
    from ..design.sweep import base_design
    try:
        return base_design(name)
    except ValueError as exc:
        raise SoftgripError(str(exc)) from None


# Handler of `design predict`.
def _predict(args) -> int:
    from ..material.laws import paper_silicone
    from ..plant.geometry import MM
    from ..plant.grasp import grasp_capacity
    from ..plant.mechanics import blocked_force, bounded_angle, contact_pressure, geometry_arrays
    from ..units import parse_mass
    geom = checked_design_from_args(args)
    if args.fingers < 1 or args.friction < 0:
        raise SoftgripError("--fingers must be >= 1 and --friction >= 0")
    p = design_pressure(args.pressure)
    law = paper_silicone()
    import math
    g = geometry_arrays(geom)
    bounded_rad, bounded = bounded_angle(g, p, law)
    angle, bounded = math.degrees(float(bounded_rad[0])), bool(bounded[0])
    p_contact = float(contact_pressure(g, law)[0])
    force = blocked_force(geom, p, law)
    cap = grasp_capacity(geom, p, law, fingers=args.fingers, friction=args.friction)
    result = {"pressure_Pa": p, "angle_deg": angle, "blocked_force_N": force, "length_mm": geom.length / MM,
              "holdable_mass_g": cap * 1e3, "fingers": args.fingers, "friction": args.friction,
              "bounded_by_contact": bounded, "contact_pressure_Pa": p_contact if math.isfinite(p_contact) else None}
    if args.mass is not None:
        m = parse_mass(args.mass)
        if m < 0:
            raise SoftgripError("mass must not be negative")
        result["mass_g"] = m * 1e3
        result["holds"] = bool(m <= cap)
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"design: W {geom.width/MM:g}  b {geom.airbag_length/MM:g}  a {geom.airbag_width/MM:g}  H {geom.airbag_depth/MM:g}  "
          f"n {geom.n_airbags}  x {geom.pitch/MM:g}  L {geom.length/MM:g} mm")
    print(f"at {p/1e3:g} kPa: bending angle {angle:.1f} deg, tip blocked force {force:.2f} N")
    if bounded:
        print(f"bounded by self-contact: the finger touches itself from {p_contact/1e3:.0f} kPa and bends no further "
              f"(the unbounded model would pass through itself)")
    line = f"grasp ({args.fingers} fingers, friction {args.friction:g}): holds up to {cap*1e3:.0f} g"
    if "holds" in result:
        line += f"; {result['mass_g']:g} g: {'holds' if result['holds'] else 'slips'}"
    print(line)
    return 0


# Handler of `design sweep`.
def _sweep(args) -> int:
    from ..design.paper_tables import GIVEN, WITHHELD
    from ..design.sweep import PARAMS, sweep, to_si
    if args.param not in PARAMS or args.param == "L":
        raise SoftgripError(f"unknown parameter {args.param!r}; choose one of W, b, a, H, n, x")
    p = design_pressure(args.pressure)
    base = _base(args.base)
    try:
        designs, angles = sweep(args.param, [to_si(args.param, v) for v in args.values], p, base)
    except ValueError as exc:
        raise SoftgripError(f"impossible design in the sweep: {exc}") from None
    results = None
    if args.fea:
        results = fea_sweep(args, designs, p)
        angles = [r.angle for r in results]
    unit = "" if args.param == "n" else " [mm]"
    table = (GIVEN.get(args.param) or WITHHELD.get(args.param) or (None,))[0]
    if args.plot:
        _plot(args.plot, args.param, args.values, angles, unit, p)
    if args.json:
        print(json.dumps({"param": args.param, "unit": unit.strip(" []") or "count", "pressure_Pa": p,
                          "base": args.base, "paper_table": table,
                          "model": "fea" if args.fea else "reduced-order",
                          "points": [{"value": v, "angle_deg": round(float(a), 3),
                                      **({} if results is None else {"contact_pressure_Pa": r.contact_pressure,
                                                                      "contact_kind": r.contact_kind})}
                                     for v, a, r in zip(args.values, angles, results or [None] * len(angles))]}))
        return 0
    head = f"| {args.param}{unit}".ljust(22) + "| " + " | ".join(f"{v:g}".rjust(6) for v in args.values) + " |"
    rule = "|" + "-" * 21 + "|" + "|".join("-" * 8 for _ in args.values) + "|"
    row = "| Bending angle [deg]".ljust(22) + "| " + " | ".join(f"{a:6.1f}" for a in angles) + " |"
    print(f"{'FE (raw angles, no global factor)' if args.fea else 'model'}, {args.base} design, {p/1e3:g} kPa" + (f" (paper Table {table})" if table and args.base == "initial" else ""))
    print(head)
    print(rule)
    print(row)
    return 0


def _plot(path, param, values, angles, unit, p) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(values, angles, "o-", label="reduced-order model")
    ax.set_xlabel(f"{param}{unit}")
    ax.set_ylabel("bending angle [deg]")
    ax.set_title(f"sweep of {param} at {p/1e3:g} kPa")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    try:
        fig.savefig(path)
    except OSError as exc:
        raise SoftgripError(f"cannot write plot {path}: {exc.strerror}") from None
    finally:
        plt.close(fig)


# Handler of `design table`.
def _table(args) -> int:
    if args.fea:
        return fea_table_cli(args)
    from ..design.table import given_comparison
    rows = given_comparison()
    mae = sum(abs(r[5]) for r in rows) / len(rows)
    if args.json:
        print(json.dumps({"rows": [dict(zip(("param", "table", "value", "paper_deg", "model_deg", "error_deg"), r))
                                   for r in rows], "mean_absolute_error_deg": mae}))
        return 0
    print("model vs seed FEA (0.07 MPa, initial design of 2.1)")
    print(f"{'table':>5} {'param':>5} {'value':>6} {'paper':>8} {'model':>8} {'error':>7}")
    for param, table, v, a_p, a_m, err in rows:
        print(f"{table:>5} {param:>5} {v:>6g} {a_p:>8.1f} {a_m:>8.1f} {err:>+7.1f}")
    print(f"mean absolute error {mae:.2f} deg over {len(rows)} points (max {max(abs(r[5]) for r in rows):.1f} deg)")
    return 0
