"""`softgrip diagnose LOG [LOG ...] [--model MODEL.toml] [--holdout LOG ...] [--report DIR] [--json] [--quiet]`."""
from __future__ import annotations

import json
import sys

from ..errors import SoftgripError


def register(sub) -> None:
    """Adds the `diagnose` command and its options to the subparsers."""
    p = sub.add_parser("diagnose", help="find where and why the plant model misses your logs",
                       description="Replays logs through the plant, locates the residual, ranks candidate "
                                   "effects on held-out data and gives a verdict (docs/diagnosis.md). "
                                   "--holdout takes the logs that follow it up to the next option; when no "
                                   "fitting log is named elsewhere, it takes its first log and the rest are "
                                   "the fitting logs.")
    p.add_argument("logs", nargs="*", metavar="LOG", help="fitting log(s) (CSV of docs/log-format.md)")
    p.add_argument("--model", metavar="MODEL.toml", help="plant config (default: the paper's rig)")
    p.add_argument("--holdout", nargs="+", action="extend", metavar="LOG", default=[],
                   help="held-out log(s) for scoring")
    p.add_argument("--report", metavar="DIR", help="write report.md, diagnosis.json and plots here")
    p.add_argument("--json", action="store_true", help="print the diagnosis as JSON instead of the summary")
    p.add_argument("--candidates", metavar="NAME,...", help="try only these candidate effects (default: all)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=handler)


def split_logs(logs: list, holdout: list) -> tuple[list, list]:
    """The fitting and held-out logs the arguments name (see the command's description)."""
    if logs:
        return list(logs), list(holdout)
    if len(holdout) >= 2:
        return list(holdout[1:]), list(holdout[:1])
    raise SoftgripError("diagnose needs at least one fitting LOG (besides --holdout)")


def handler(args) -> int:
    """`diagnose`: diagnoses the logs against the plant config and prints or writes the result; args: the parsed command
    line; returns the exit status.
    """
    from ..diagnosis import diagnose
    from ..plant import PlantConfig
    logs, holdout = split_logs(args.logs, args.holdout)
    cfg = None
    if args.model:
        try:
            cfg = PlantConfig.load(args.model)
        except OSError as exc:
            raise SoftgripError(f"cannot read {args.model}: {exc.strerror}") from None
        except (ValueError, TypeError, KeyError) as exc:
            raise SoftgripError(f"{args.model}: {exc}") from None
    progress = None if args.quiet else (lambda text: print(f"diagnose: {text}", file=sys.stderr, flush=True))
    names = None
    if args.candidates:
        from ..diagnosis.candidates import library
        known = [c.name for c in library(cfg or PlantConfig())]
        names = [n.strip() for n in args.candidates.split(",") if n.strip()]
        unknown = [n for n in names if n not in known]
        if unknown:
            raise SoftgripError(f"unknown candidate(s) {', '.join(unknown)}; known: {', '.join(known)}")
    d = diagnose(logs, holdout=holdout, config=cfg, candidates=names, progress=progress)
    if args.report:
        from ..diagnosis.report import write_report
        path = write_report(d, args.report)
        if not args.json:
            print(f"report: {path}")
    if args.json:
        print(json.dumps(d.to_dict(), indent=2))
    else:
        print(d.summary)
    return 0
