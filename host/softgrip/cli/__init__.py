"""The `softgrip` command line. Each module in this package that defines `register(subparsers)`
adds its commands; `main` dispatches and turns SoftgripError into one line and a non-zero exit."""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from ..errors import SoftgripError


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit 2."""

    def error(self, message: str):
        """Prints the usage error as one line and exits with status 2."""
        self.exit(2, f"softgrip: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    """Builds the argument parser from every command module in this package."""
    parser = OneLineParser(prog="softgrip", description="Pneumatic soft-gripper toolkit.")
    parser.add_argument("--port", help="serial device path or pyserial URL (loop://, socket://host:port, /dev/pts/N)")
    parser.add_argument("--baud", type=int, default=None, help="baud rate (default: the firmware's 250000)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(module, "register"):
            module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script: runs the command; a SoftgripError is one line on stderr and a non-zero exit
    status.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except SoftgripError as exc:
        print(f"softgrip: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("softgrip: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1


if __name__ == "__main__":
    sys.exit(main())
