"""Runs every benchmark module, prints one table, writes build/bench.json."""
from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import sys
import time
import traceback
from pathlib import Path

from . import Figure
from . import __path__ as PACKAGE_PATH

ORDER = ["firmware", "host", "emulator", "plant", "design", "mould", "diagnosis", "material"]


def _modules(only: list[str] | None):
    names = [m.name for m in pkgutil.iter_modules(PACKAGE_PATH) if not m.name.startswith("_")]
    names.sort(key=lambda n: (ORDER.index(n) if n in ORDER else len(ORDER), n))
    return [n for n in names if not only or n in only]


def _plain(o):
    # numpy scalars (bool_, float64, int64) that a module left in a Figure.
    return o.item() if hasattr(o, "item") else str(o)


def main(argv=None) -> int:
    """The `python -m softgrip.bench` command: runs the chosen parts, prints their figures, writes them as JSON; returns
    the exit status.
    """
    ap = argparse.ArgumentParser(prog="softgrip.bench", description=__doc__)
    ap.add_argument("parts", nargs="*", help="only these parts (default: all)")
    ap.add_argument("--json", default="build/bench.json", help="where to write the figures")
    args = ap.parse_args(argv)
    rows: list[tuple[str, Figure]] = []
    failed = []
    for name in _modules(args.parts):
        t0 = time.perf_counter()
        try:
            figures = importlib.import_module(f"softgrip.bench.{name}").run()
        except Exception as exc:  # a broken part is reported, the others still run
            traceback.print_exc()
            failed.append(f"{name}: {exc}")
            continue
        rows += [(name, f) for f in figures]
        print(f"[bench] {name}: {len(figures)} figures in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    w = max([len(f.name) for _, f in rows] + [10])
    print(f"{'part':<10} {'figure':<{w}} {'value':>14} {'unit':<10} {'target':<16} {'ok':<4} baseline / note")
    for part, f in rows:
        ok = "" if f.ok is None else ("yes" if f.ok else "NO")
        extra = "; ".join(x for x in (f.baseline, f.note) if x)
        print(f"{part:<10} {f.name:<{w}} {f.value:>14.6g} {f.unit:<10} {f.target:<16} {ok:<4} {extra}")
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"figures": [{"part": p, **f.as_dict()} for p, f in rows], "failed": failed}, indent=2,
                              default=_plain))
    print(f"wrote {out}")
    for msg in failed:
        print(f"bench: part failed: {msg}", file=sys.stderr)
    return 1 if failed or any(f.ok is False for _, f in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
