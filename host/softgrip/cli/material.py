"""`softgrip material fit TEST.csv`: hyperelastic fits from a tensile test, the paper's E -> G -> C10 chain,
a recommendation, a plot and the plant's [material] config table."""
from __future__ import annotations

import datetime
import json
import sys
from pathlib import Path

from ..errors import SoftgripError
from ..units import parse_length


def register(subparsers) -> None:
    """Adds `softgrip material fit` and its options to the subparsers (specimen lengths in mm by default)."""
    material = subparsers.add_parser("material", help="material characterisation from tensile tests")
    sub = material.add_subparsers(dest="material_command", metavar="ACTION")
    material.set_defaults(func=lambda args: _help(material))
    fit = sub.add_parser("fit", help="fit hyperelastic laws to a tensile test (force-displacement or stress-strain CSV)",
                         description="Reads a tensile test, trims slack and fracture, reports the paper's small-strain "
                                     "E -> G -> C10 chain and Neo-Hookean, Mooney-Rivlin, Yeoh and Ogden (1- and 2-term) "
                                     "fits with uncertainties, and recommends one.")
    fit.add_argument("test", metavar="TEST.csv", help="CSV with unit-bearing headers, e.g. displacement_mm,force_N")
    fit.add_argument("--gauge-length", default="25", metavar="MM", help="gauge length (default 25 mm, GB/T 528 type 1)")
    fit.add_argument("--width", default="5", metavar="MM", help="gauge-section width (default 5 mm, GB/T 528 type 1)")
    fit.add_argument("--thickness", default="2", metavar="MM", help="specimen thickness (default 2 mm, GB/T 528 type 1)")
    fit.add_argument("--model", default="all", choices=["neo-hookean", "mooney-rivlin", "yeoh", "ogden", "all"],
                     help="model(s) to fit; ogden fits the 1- and the 2-term form (default all)")
    fit.add_argument("--column", action="append", default=[], metavar="QTY=NAME",
                     help="use column NAME for QTY (force, displacement, stress, strain); repeatable")
    fit.add_argument("--unit", action="append", default=[], metavar="QTY=UNIT",
                     help="unit of QTY when the header has none (or to override it), e.g. force=kN; repeatable")
    fit.add_argument("--json", action="store_true", help="print the analysis as JSON (SI units) instead of text")
    fit.add_argument("--plot", metavar="PNG", help="write a plot of the data, trims, fits and residuals")
    fit.add_argument("--write-config", metavar="TOML",
                     help="write the recommended material as the plant config's [material] table (replaces it in an existing file)")
    fit.set_defaults(func=run_fit)


# Prints the material command's help.
def _help(parser) -> int:
    parser.print_help()
    return 2


# Parses repeated QTY=VALUE options into a dict.
def _pairs(items: list[str], option: str) -> dict[str, str]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise SoftgripError(f"{option} {item!r}: expected QTY=VALUE, e.g. {option} force=N")
        out[key.strip().lower()] = value.strip()
    return out


def run_fit(args) -> int:
    """`material fit`: runs the fit and writes the requested outputs; args: the parsed command line; returns the exit
    status.
    """
    from ..material.analysis import analyse_file
    from ..material.report import to_json, to_text

    geometry = {name: parse_length(getattr(args, name)) for name in ("gauge_length", "width", "thickness")}
    analysis = analyse_file(args.test, models=args.model, columns=_pairs(args.column, "--column"),
                            units=_pairs(args.unit, "--unit"), **geometry)
    notes = []
    if args.plot:
        from ..material.plot import plot
        notes.append(f"plot written to {plot(analysis, args.plot)}")
    if args.write_config:
        from ..material.config import write_material
        f = analysis.chosen
        comments = [f"fitted by `softgrip material fit` from {Path(args.test).name} on {datetime.date.today()}: "
                    f"{f.key}, rms {100 * f.rms_relative:.2g} % of peak stress, within 5 % of the data from "
                    f"{_pct(f.within['from_strain'])} to {_pct(f.within['to_strain'])} strain; SI units (Pa)"]
        write_material(args.write_config, f.law, comments)
        notes.append(f"[material] ({f.law.name}) written to {args.write_config}")
    if args.json:
        out = to_json(analysis)
        out["outputs"] = notes
        json.dump(out, sys.stdout, indent=2, default=float)
        print()
    else:
        print(to_text(analysis))
        for note in notes:
            print(note)
    return 0


# Percent text of a strain (or '-').
def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.3g} %"
