"""`softgrip info`: identity, settings, faults and link counters of the board."""
from __future__ import annotations

import json

from .. import protocol as P
from ..client import channel_fault_names
from ._common import open_device


def register(sub) -> None:
    """Adds the `info` command and its options to the subparsers."""
    p = sub.add_parser("info", help="identity, settings, faults and counters of the board")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args) -> int:
    """`info`: prints what the board is and how it is; args: the parsed command line; returns the exit status."""
    with open_device(args) as dev:
        ident, status, settings = dev.identity, dev.status(), dev.settings()
    if args.json:
        print(json.dumps({"identity": vars(ident), "status": vars(status), "settings": settings}, indent=2))
        return 0
    print(f"firmware   softgrip {ident.firmware_version} (git {ident.git_hash:08x}), protocol {ident.protocol_version}, "
          f"schema 0x{ident.schema_hash:08X}")
    print(f"board      {ident.channels} channels, {ident.baud} Bd, rx {ident.rx_buffer} B, tx {ident.tx_buffer} B, "
          f"{ident.trajectory_points} trajectory points per channel")
    print(f"reset      {', '.join(ident.reset_causes()) or 'unknown'}; up {status.uptime:.1f} s; "
          f"worst control tick {status.tick_max} cycles")
    gen = ident.settings_generation
    print(f"stored     {f'settings generation {gen} (EEPROM slot {gen % 2})' if gen else 'no valid settings image: defaults'}")
    print(f"faults     {', '.join(status.fault_names()) or 'none'}")
    for i, bits in enumerate(status.channel_faults, 1):
        if bits:
            print(f"  ch{i}     {', '.join(channel_fault_names(bits))}")
    print("counters   " + ", ".join(f"{k} {v}" for k, v in status.counters.items()))
    print("settings")
    for name, value in settings.items():
        spec = P.SETTINGS[name]
        shown = ", ".join(f"{v:g}" for v in value) if isinstance(value, list) else f"{value:g}"
        print(f"  {name:<14} {shown} {spec.unit}")
    return 0
