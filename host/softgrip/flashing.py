"""Flashing the firmware: avrdude through the Mega's stk500v2 bootloader, or PlatformIO."""
from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

from .errors import SoftgripError

REPO = Path(__file__).resolve().parents[2]
HEX = REPO / "build" / "firmware" / "softgrip-mega2560.hex"
SOURCES = [REPO / "firmware", REPO / "protocol"]


def needs_build(hex_path: Path = HEX) -> bool:
    """True when the HEX is missing or older than any firmware source."""
    if not hex_path.exists():
        return True
    built = hex_path.stat().st_mtime
    return any(p.stat().st_mtime > built for d in SOURCES if d.exists() for p in d.rglob("*") if p.is_file())


def build_firmware() -> Path:
    """Builds the firmware with `make firmware` in the checkout; returns the HEX path."""
    if not (REPO / "Makefile").exists():
        raise SoftgripError("no softgrip checkout to build from; pass --hex FILE")
    if shutil.which("make") is None:
        raise SoftgripError("make not found: install it (apt install make) or pass --hex FILE")
    proc = subprocess.run(["make", "-C", str(REPO), "firmware"], capture_output=True, text=True)
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["unknown error"]
        raise SoftgripError(f"firmware build failed: {tail[0]}")
    return HEX


def avrdude_command(port: str, hex_path: Path, baud: int = 115200) -> list[str]:
    """The avrdude command line that writes and verifies `hex_path` through the bootloader on `port` at baud (bit/s)."""
    return ["avrdude", "-c", "wiring", "-p", "m2560", "-b", str(baud), "-D", "-P", port,
            "-U", f"flash:w:{hex_path}:i"]


def pulse_dtr(port: str, low: float = 0.05) -> None:
    """Drops DTR for `low` s through the termios (speed B0, the POSIX hang-up, which USB serial drivers turn into DTR
    low) and raises it again: the Mega's auto-reset edge, into its bootloader. avrdude toggles DTR itself with
    TIOCMSET, which ports without modem lines (the emulator's pty) refuse; this pulse resets those boards too. The
    port is left with HUPCL clear, so closing it keeps DTR up.
    """
    try:
        import termios
    except ImportError:                      # no termios (Windows): avrdude's own toggle does it
        return
    try:
        fd = os.open(port, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError as exc:
        raise SoftgripError(f"cannot open {port}: {exc.strerror}") from None
    try:
        attrs = termios.tcgetattr(fd)
        attrs[2] &= ~termios.HUPCL
        speeds = attrs[4], attrs[5]
        attrs[4] = attrs[5] = termios.B0
        termios.tcsetattr(fd, termios.TCSANOW, attrs)
        time.sleep(low)
        attrs[4], attrs[5] = speeds if speeds[0] != termios.B0 else (termios.B115200, termios.B115200)
        termios.tcsetattr(fd, termios.TCSANOW, attrs)
    except termios.error:
        pass                                 # not a terminal (a socket, a file): nothing to pulse
    finally:
        os.close(fd)


def flash_avrdude(port: str, hex_path: Path, timeout: float = 180.0) -> str:
    """Flashes with avrdude within timeout (s); raises SoftgripError with avrdude's last meaningful line on failure."""
    if shutil.which("avrdude") is None:
        raise SoftgripError("avrdude not found: install it (apt install avrdude), or PlatformIO (pip install platformio)")
    pulse_dtr(port)
    try:
        proc = subprocess.run(avrdude_command(port, hex_path), capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise SoftgripError(f"avrdude did not finish within {timeout:g} s on {port}") from None
    out = proc.stderr + proc.stdout
    if proc.returncode != 0:
        lines = [ln.strip() for ln in out.splitlines() if "error" in ln.lower() or "not in sync" in ln.lower()]
        raise SoftgripError(f"avrdude failed on {port}: {(lines or out.strip().splitlines() or ['no output'])[-1]}")
    return out


def flash_platformio(port: str) -> str:
    """Flashes with PlatformIO (`pio run -e mega2560 -t upload`)."""
    pio = shutil.which("pio") or shutil.which("platformio")
    if pio is None:
        raise SoftgripError("PlatformIO not found: pip install platformio, or use --method avrdude")
    proc = subprocess.run([pio, "run", "-d", str(REPO), "-e", "mega2560", "-t", "upload", "--upload-port", port],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise SoftgripError("pio upload failed: " + ((proc.stderr or proc.stdout).strip().splitlines() or ["unknown error"])[-1])
    return proc.stdout
