"""Opening serial links by path or pyserial URL, and finding attached boards."""
from __future__ import annotations

import serial
from serial.tools import list_ports

try:
    import termios
except ImportError:  # not POSIX
    termios = None

from .errors import SoftgripError

DEFAULT_BAUD = 250000
# USB VID:PID pairs of Arduino Mega 2560 boards (official and common clones).
MEGA_IDS = {(0x2341, 0x0042), (0x2341, 0x0010), (0x2A03, 0x0042), (0x2341, 0x0242)}
CLONE_IDS = {(0x1A86, 0x7523), (0x0403, 0x6001), (0x10C4, 0xEA60)}  # CH340, FT232, CP210x
EMULATOR_HINT = "start the emulated board with `softgrip emulate` and pass the port it prints with --port"


def open_link(port: str, baud: int = DEFAULT_BAUD, timeout: float = 0.05) -> serial.SerialBase:
    """Opens a serial link at baud (bit/s) with a read timeout (s): a device path (/dev/ttyACM0, /dev/pts/3, COM3) or a
    URL (loop://, socket://host:port).
    """
    try:
        link = serial.serial_for_url(port, baudrate=baud, timeout=timeout, write_timeout=2.0)
    except (serial.SerialException, ValueError, OSError) as exc:
        raise SoftgripError(f"cannot open {port}: {_first_line(exc)}") from None
    _keep_dtr_on_close(link)
    return link


# Clears HUPCL so DTR stays up when the port closes: a stock Mega then resets only on the first open,
# and a setpoint given by one command survives the next command's open.
def _keep_dtr_on_close(link) -> None:
    if termios is None:
        return
    try:
        fd = link.fileno()
        attrs = termios.tcgetattr(fd)
        attrs[2] &= ~termios.HUPCL
        termios.tcsetattr(fd, termios.TCSANOW, attrs)
    except (AttributeError, OSError, ValueError, serial.SerialException, termios.error):
        pass


def _first_line(exc: Exception) -> str:
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0]


def resets_on_open(port: str) -> bool:
    """True when a port is a real USB serial device, where opening it resets the board into its bootloader."""
    return "://" not in port


def list_serial_ports() -> list[tuple[str, str, str]]:
    """Lists serial ports as (device, description, likelihood) with likelihood "mega", "maybe" or ""."""
    out = []
    for p in sorted(list_ports.comports(), key=lambda p: p.device):
        ids = (p.vid, p.pid) if p.vid is not None else None
        kind = "mega" if ids in MEGA_IDS else ("maybe" if ids in CLONE_IDS else "")
        if kind == "" and p.description and "mega" in p.description.lower():
            kind = "mega"
        desc = p.description or ""
        if ids:
            desc += f" [{ids[0]:04X}:{ids[1]:04X}]"
        out.append((p.device, desc, kind))
    return out


def find_port(port: str | None) -> str:
    """The port to use: the one given, else the single attached Mega; otherwise a one-line error saying what to do."""
    if port:
        return port
    candidates = [d for d, _, kind in list_serial_ports() if kind == "mega"]
    if not candidates:
        candidates = [d for d, _, kind in list_serial_ports() if kind == "maybe"]
    if len(candidates) == 1:
        return candidates[0]
    if not candidates:
        raise SoftgripError(f"no board found; connect a Mega 2560, or {EMULATOR_HINT}")
    raise SoftgripError(f"several boards found ({', '.join(candidates)}); choose one with --port")
