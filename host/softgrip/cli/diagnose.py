"""`softgrip diagnose LOG [LOG ...] [--model MODEL.toml] [--holdout LOG ...] [--report DIR] [--json]`."""
from __future__ import annotations

import json

from ..errors import SoftgripError


def register(sub) -> None:
    p = sub.add_parser("diagnose", help="find where and why the plant model misses your logs",
                       description="Replays logs through the plant, locates the residual, ranks candidate "
                                   "effects on held-out data and gives a verdict (docs/diagnosis.md).")
    p.add_argument("logs", nargs="+", metavar="LOG", help="fitting log(s) (CSV of docs/log-format.md)")
    p.add_argument("--model", metavar="MODEL.toml", help="plant config (default: the paper's rig)")
    p.add_argument("--holdout", nargs="+", metavar="LOG", default=[], help="held-out log(s) for scoring")
    p.add_argument("--report", metavar="DIR", help="write report.md, diagnosis.json and plots here")
    p.add_argument("--json", action="store_true", help="print the diagnosis as JSON instead of the summary")
    p.set_defaults(func=handler)


def handler(args) -> int:
    from ..diagnosis import diagnose
    from ..plant import PlantConfig
    cfg = None
    if args.model:
        try:
            cfg = PlantConfig.load(args.model)
        except OSError as exc:
            raise SoftgripError(f"cannot read {args.model}: {exc.strerror}") from None
        except ValueError as exc:
            raise SoftgripError(f"{args.model}: {exc}") from None
    d = diagnose(args.logs, holdout=args.holdout, config=cfg)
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
