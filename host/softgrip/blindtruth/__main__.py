"""python -m softgrip.blindtruth --seed S --out DIR [--cases N]: writes blind validation cases."""
from __future__ import annotations

import argparse
import sys
import time

from .generate import DEFAULT_CASES, generate


def main(argv=None) -> int:
    """The `python -m softgrip.blindtruth` command: writes the blind cases for a seed and prints what it wrote; returns
    the exit status.
    """
    ap = argparse.ArgumentParser(prog="python -m softgrip.blindtruth", description=__doc__.split(":")[1].strip())
    ap.add_argument("--seed", type=int, required=True, help="case seed (keep validation seeds untuned)")
    ap.add_argument("--out", required=True, help="output directory (one folder per case)")
    ap.add_argument("--cases", type=int, default=None, help=f"number of cases (default {DEFAULT_CASES})")
    args = ap.parse_args(argv)
    if args.cases is not None and args.cases < 1:
        ap.error("--cases must be at least 1")
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        answers = generate(args.seed, args.out, args.cases)
    except OSError as exc:
        print(f"error: cannot write cases to {args.out}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    kinds = {}
    for a in answers:
        kinds[a["kind"]] = kinds.get(a["kind"], 0) + 1
    print(f"{len(answers)} cases in {args.out} ({', '.join(f'{k} {v}' for k, v in sorted(kinds.items()))}) "
          f"in {time.perf_counter() - t0:.1f} s ({time.process_time() - c0:.1f} s CPU)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
