"""`softgrip ports`: list serial ports and mark likely Megas."""
from __future__ import annotations

from ..transport import EMULATOR_HINT, list_serial_ports


def register(sub) -> None:
    """Adds the `ports` command and its options to the subparsers."""
    p = sub.add_parser("ports", help="list serial ports, marking likely Arduino Megas")
    p.set_defaults(func=run)


def run(args) -> int:
    """`ports`: prints one line per serial port; args: the parsed command line; returns the exit status."""
    ports = list_serial_ports()
    if not ports:
        print(f"no serial ports found; {EMULATOR_HINT}")
        return 0
    for device, desc, kind in ports:
        mark = {"mega": "  <- Arduino Mega 2560", "maybe": "  <- USB serial (maybe a Mega clone)"}.get(kind, "")
        print(f"{device:<24} {desc}{mark}")
    return 0
