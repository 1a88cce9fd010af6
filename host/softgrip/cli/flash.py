"""`softgrip flash`: build (when needed) and write the firmware to a Mega through its bootloader."""
from __future__ import annotations

import shutil
import sys
from pathlib import Path

from ..errors import SoftgripError
from ..flashing import HEX, build_firmware, flash_avrdude, flash_platformio, needs_build
from ..transport import find_port


def register(sub) -> None:
    """Adds the `flash` command and its options to the subparsers."""
    p = sub.add_parser("flash", help="write the firmware to the board (avrdude -c wiring, or PlatformIO)")
    p.add_argument("--hex", default=None, help="HEX file to write (default: build/firmware/softgrip-mega2560.hex, "
                                               "built first when missing or stale)")
    p.add_argument("--method", choices=["auto", "avrdude", "pio"], default="auto",
                   help="auto: avrdude when installed, else PlatformIO")
    p.set_defaults(func=run)


def run(args) -> int:
    """`flash`: builds if needed, flashes, and confirms the board answers; args: the parsed command line; returns the
    exit status.
    """
    port = find_port(args.port)
    method = args.method
    if method == "auto":
        method = "avrdude" if shutil.which("avrdude") else ("pio" if shutil.which("pio") else "avrdude")
    if method == "pio":
        flash_platformio(port)
    else:
        hex_path = Path(args.hex) if args.hex else HEX
        if args.hex and not hex_path.exists():
            raise SoftgripError(f"no such HEX file: {hex_path}")
        if not args.hex and needs_build(hex_path):
            print("building firmware ...", file=sys.stderr)
            hex_path = build_firmware()
        print(f"flashing {hex_path} to {port} ...", file=sys.stderr)
        flash_avrdude(port, hex_path)
    from ..client import Device
    with Device.open(port, timeout=10.0) as dev:
        ident = dev.identity
    print(f"flashed: softgrip {ident.firmware_version} (git {ident.git_hash:08x}) answers on {port}")
    return 0
