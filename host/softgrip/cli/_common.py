"""Helpers shared by the board commands: opening the device, reading channel and pressure arguments."""
from __future__ import annotations

import argparse

from ..client import Device
from ..transport import find_port


def open_device(args, timeout: float = 5.0) -> Device:
    """Opens the board named by --port (or the single attached Mega) at --baud (bit/s), waiting up to timeout (s), and
    checks its identity.
    """
    return Device.open(find_port(args.port), baud=args.baud, timeout=timeout)


def channel_arg(text: str):
    """Reads a channel argument: "all" or 1..n (checked against the board later)."""
    if text.lower() == "all":
        return "all"
    try:
        ch = int(text)
    except ValueError:
        ch = 0
    if ch < 1:
        raise argparse.ArgumentTypeError(f"channel must be a number from 1 or 'all', not {text!r}")
    return ch


def channel_list(dev: Device, ch) -> list[int]:
    """The channels an argument names, as a list of 1-based numbers."""
    return list(range(1, dev.channels + 1)) if ch in (None, "all") else [ch]
