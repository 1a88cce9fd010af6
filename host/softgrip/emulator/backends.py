"""Where the harnesses and firmware images live, and building them with make when needed."""
from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

from ..errors import SoftgripError

REPO = Path(__file__).resolve().parents[3]
BUILD = REPO / "build"
ELF = BUILD / "firmware" / "softgrip-mega2560.elf"
HEX = BUILD / "firmware" / "softgrip-mega2560.hex"
AVR_HARNESS = BUILD / "emulator" / "softgrip-avr-harness"
NATIVE_HARNESS = BUILD / "emulator" / "softgrip-native-harness"
BOOTLOADER_CANDIDATES = (
    Path("/usr/share/arduino/hardware/arduino/avr/bootloaders/stk500v2/stk500boot_v2_mega2560.hex"),
)
BACKENDS = ("avr", "native")
_built: set[str] = set()


def make(target: str) -> None:
    """Runs `make TARGET` in the checkout once per process (make itself skips up-to-date files)."""
    if target in _built:
        return
    if not (REPO / "Makefile").exists() or shutil.which("make") is None:
        raise SoftgripError(f"cannot build {target}: needs the softgrip checkout and make")
    proc = subprocess.run(["make", "-s", "-C", str(REPO), target], capture_output=True, text=True)
    if proc.returncode != 0:
        lines = (proc.stderr or proc.stdout).strip().splitlines() or ["no output"]
        err = [ln for ln in lines if "error" in ln.lower()] or lines
        raise SoftgripError(f"`make {target}` failed: {err[-1].strip()}")
    _built.add(target)


def simavr_available() -> bool:
    """True when simavr's library and headers are installed (the avr backend can be built)."""
    return Path("/usr/include/simavr/sim_avr.h").exists() or shutil.which("simavr") is not None


def default_backend() -> str:
    """The default backend: avr where simavr is installed, native otherwise."""
    return "avr" if simavr_available() else "native"


def bootloader_hex() -> Path:
    """The Mega's stk500v2 bootloader image shipped by Debian's arduino-core-avr."""
    for p in BOOTLOADER_CANDIDATES:
        if p.exists():
            return p
    raise SoftgripError("stk500boot_v2_mega2560.hex not found: install the Debian package arduino-core-avr")


def harness_command(backend: str, firmware: Path | None = None, bootloader: bool = False,
                    eeprom_file: Path | None = None, preload: bool = True) -> list[str]:
    """The harness command line for a backend; builds what is missing."""
    if backend not in BACKENDS:
        raise SoftgripError(f"unknown emulator backend {backend!r}; choose avr or native")
    if backend == "avr":
        if not simavr_available():
            raise SoftgripError("the avr backend needs simavr: install libsimavr-dev (or use --backend native)")
        make("harness-avr")
        if bootloader:
            cmd = [str(AVR_HARNESS), "--bootloader", str(bootloader_hex())]
            if preload:                   # a Mega that already carries firmware; else flash starts erased
                if firmware is None:
                    make("firmware")
                app = firmware or HEX
                if app.suffix != ".hex" or not app.exists():
                    raise SoftgripError(f"with --bootloader the firmware must be an Intel HEX file, not {app}")
                cmd += ["--hex", str(app)]
            return cmd
        if firmware is None:
            make("firmware")
            firmware = ELF
        if not firmware.exists():
            raise SoftgripError(f"firmware image {firmware} not found (run `make firmware`)")
        return [str(AVR_HARNESS), str(firmware)]
    if bootloader:
        raise SoftgripError("--bootloader needs the avr backend: the native backend runs the core, not a flash image")
    make("harness-native")
    if eeprom_file is None:
        eeprom_file = Path(tempfile.mkstemp(prefix="softgrip-eeprom-", suffix=".bin")[1])
    return [str(NATIVE_HARNESS), "--eeprom", str(eeprom_file)]
