"""`softgrip design mould`: the printable mould of a finger design (lengths in mm unless a unit is given)."""
from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

from ..errors import SoftgripError
from ..units import parse_length

DENSITY = {"kg/m3": 1.0, "g/cm3": 1e3, "g/cc": 1e3, "g/ml": 1e3}
_EXTRA_FLAGS = {"groove-depth": "groove_depth"}


def add_mould_action(sub) -> None:
    """Adds the `mould` action and its options (lengths in mm by default) to the `design` command's subparsers."""
    from .design_flags import add_design_flags
    p = sub.add_parser("mould", help="printable mould parts (STL, 3MF), preview and casting sheet of one design")
    add_design_flags(p, _EXTRA_FLAGS)
    p.add_argument("--passage", type=float, default=None, help="air passage cross-section in mm^2")
    p.add_argument("--tube-od", default="4mm", help="outer diameter of the supply tube (default 4mm)")
    p.add_argument("--min-wall", default="0.8mm", help="thinnest printed or cast wall (default 0.8mm)")
    p.add_argument("--nozzle", default="0.4mm", help="printer nozzle diameter (default 0.4mm)")
    p.add_argument("--draft", type=float, default=1.0, help="draft of the cores and groove ribs in degrees (default 1)")
    p.add_argument("--density", default=None,
                   help="silicone density, e.g. 1.08g/cm3 or 1080kg/m3 (default: 1.07 g/cm3, an estimate)")
    p.add_argument("--no-preview", action="store_true", help="skip preview.png and section.png")
    p.add_argument("--out", required=True, help="directory for the parts, pictures and casting.md")
    p.set_defaults(func=_mould)


def _density(text: str) -> float:
    t = text.replace(" ", "").lower().replace("^", "").replace("³", "3")
    for unit, scale in DENSITY.items():
        if t.endswith(unit):
            try:
                return float(t[: -len(unit)]) * scale
            except ValueError:
                break
    raise SoftgripError(f"cannot read density {text!r}: give a number with g/cm3 or kg/m3, e.g. 1.07g/cm3")


# Handler of `design mould`.
def _mould(args) -> int:
    from ..design.mould import MouldError, MouldOptions, build_mould
    from ..design.mould.write import mould_files, write_files
    from ..plant.geometry import MM
    from .design_flags import design_from_args
    start = time.perf_counter()
    geom = design_from_args(args, _EXTRA_FLAGS)
    changes = {}
    if args.passage is not None:
        changes["passage_area"] = args.passage * MM * MM
    opts = MouldOptions(tube_od=parse_length(args.tube_od), min_wall=parse_length(args.min_wall),
                        nozzle=parse_length(args.nozzle), draft_deg=args.draft)
    if args.density is not None:
        rho = _density(args.density)
        if not 100.0 <= rho <= 5000.0:
            raise SoftgripError(f"density {args.density!r} is not a silicone's (expected about 1.0-1.5 g/cm3)")
        opts = replace(opts, density=rho, density_given=True)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise SoftgripError(f"--out {args.out!r} is a file, not a directory")
    try:
        mould = build_mould(replace(geom, **changes), opts)
    except MouldError as exc:
        raise SoftgripError(str(exc)) from None
    files = mould_files(mould, preview=not args.no_preview)
    try:
        paths = write_files(files, out)
    except OSError as exc:
        raise SoftgripError(f"cannot write the mould to {args.out}: {exc.strerror}") from None
    body, base = mould.body_cavity().volume(), mould.base_cavity().volume()
    print(f"mould for L {mould.geometry.length / MM:g} mm, "
          f"{mould.geometry.n_airbags} airbags: {len(paths)} files in {out}")
    print(f"silicone {(body + base) * 1e6:.2f} cm^3 (body {body * 1e6:.2f} + base {base * 1e6:.2f}), "
          f"{(body + base) * opts.density * 1e3:.1f} g at {opts.density / 1e3:.3f} g/cm^3"
          f"{'' if opts.density_given else ' (estimate)'}; see casting.md")
    print(f"done in {time.perf_counter() - start:.1f} s")
    return 0
