"""Python end of the lockstep protocol (host/softgrip/emulator/harness/lockstep.h): drives one harness process."""
from __future__ import annotations

import struct
import subprocess
import tempfile
from dataclasses import dataclass, field

from ..errors import SoftgripError

F_CPU = 16_000_000
ADC_UNIT_V = 100e-6
VREF_INDEX = 0xFE
CPU_DONE, CPU_CRASHED = 6, 7


class HarnessDied(SoftgripError):
    """The harness process exited or broke the protocol (a simavr abort, a crashed native core)."""


@dataclass
class Step:
    """What one advance produced: output edges (cycle, kind, value), UART bytes, the cycle it ended at."""
    edges: list = field(default_factory=list)   # (cycle, 'A'|'C'|'B'|'M', value); 'M' value is duty 0..65535
    uart: bytearray = field(default_factory=bytearray)
    cycle: int = 0
    stopped: int = 0                            # CPU_DONE / CPU_CRASHED when the MCU stopped during the step


@dataclass
class HarnessStats:
    """Counters from the harness: cycles, control-tick cost from the GPIOR0 marker, UART counters."""
    cycle: int
    ticks: int
    tick_sum: int
    tick_max: int
    tick_last: int
    rx_overruns: int
    rx_bytes: int
    tx_bytes: int
    resets: int
    uart_cycles_per_byte: int


class Harness:
    """One harness process (avr or native) speaking the lockstep protocol over pipes."""

    def __init__(self, argv: list[str]):
        self.argv = list(argv)
        self._err = tempfile.TemporaryFile()        # a file, not a pipe: a chatty harness can never block on it
        try:
            self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                         stderr=self._err, bufsize=0)
        except OSError as exc:
            self._err.close()
            raise SoftgripError(f"cannot start emulator harness {argv[0]}: {exc}") from exc
        self._out = self.proc.stdout
        self._in = self.proc.stdin
        self.cycle = 0

    # Sends raw command bytes.
    def _send(self, data: bytes) -> None:
        try:
            self._in.write(data)
        except (BrokenPipeError, OSError, ValueError) as exc:
            raise self._died() from exc

    # Reads exactly n bytes of reply.
    def _read(self, n: int) -> bytes:
        buf = b""
        while len(buf) < n:
            chunk = self._out.read(n - len(buf))
            if not chunk:
                raise self._died()
            buf += chunk
        return buf

    # Builds the error for a harness that went away, with its last stderr line.
    def _died(self) -> HarnessDied:
        try:
            self.proc.wait(timeout=2)
            self._err.seek(0)
            err = self._err.read().decode(errors="replace").strip().splitlines()
        except Exception:  # noqa: BLE001 - best effort diagnostics only
            err = []
        tail = err[-1] if err else "no message"
        return HarnessDied(f"emulator harness exited (code {self.proc.returncode}): {tail}")

    # Runs the MCU for n cycles and collects what it did.
    def advance(self, cycles: int) -> Step:
        self._send(b"A" + struct.pack("<I", cycles))
        return self._read_until_done()

    # Parses events until the 'D' that ends a command.
    def _read_until_done(self) -> Step:
        step = Step()
        read = self._read
        while True:
            op = read(1)
            if op == b"T":
                n = read(1)[0]
                step.uart += read(n)
            elif op == b"P":
                cyc, port, val = struct.unpack("<QBB", read(10))
                step.edges.append((cyc, chr(port), val))
            elif op == b"M":
                cyc, duty = struct.unpack("<QH", read(10))
                step.edges.append((cyc, "M", duty))
            elif op == b"C":
                step.stopped = read(1)[0]
            elif op == b"D":
                step.cycle = struct.unpack("<Q", read(8))[0]
                self.cycle = step.cycle
                return step
            else:
                raise HarnessDied(f"emulator harness protocol error: unexpected byte {op!r}")

    # Sets analog input `index` (0..15) to volts.
    def set_analog(self, index: int, volts: float) -> None:
        units = max(0, int(round(volts / ADC_UNIT_V)))
        self._send(struct.pack("<cBI", b"V", index, units))

    # Sets several analog inputs at once (one pipe write).
    def set_analogs(self, volts: dict[int, float]) -> None:
        self._send(b"".join(struct.pack("<cBI", b"V", i, max(0, int(round(v / ADC_UNIT_V))))
                            for i, v in volts.items()))

    # Sets the ADC reference (AVCC), volts.
    def set_vref(self, volts: float) -> None:
        self.set_analog(VREF_INDEX, volts)

    # Queues bytes from the host; the harness delivers them at the UART line rate.
    def uart_in(self, data: bytes) -> None:
        for i in range(0, len(data), 65535):
            part = data[i:i + 65535]
            self._send(b"U" + struct.pack("<H", len(part)) + part)

    # Sets the e-stop input (pressed = pulled low).
    def set_estop(self, pressed: bool) -> None:
        self._send(b"E" + bytes([0 if pressed else 1]))

    # Resets the MCU with the given MCUSR reset-cause bits (2 = external reset, as DTR does).
    def reset(self, mcusr: int = 2) -> Step:
        self._send(b"X" + bytes([mcusr]))
        return self._read_until_done()

    # Reads the harness counters.
    def stats(self) -> HarnessStats:
        self._send(b"S")
        op = self._read(1)
        if op != b"S":
            raise HarnessDied(f"emulator harness protocol error: expected stats, got {op!r}")
        return HarnessStats(*struct.unpack("<QQQIIIIIII", self._read(52)))

    # Writes EEPROM bytes (kept across resets inside this harness process).
    def eeprom_write(self, addr: int, data: bytes) -> None:
        self._send(b"W" + struct.pack("<HH", addr, len(data)) + bytes(data))

    # Reads EEPROM bytes.
    def eeprom_read(self, addr: int, n: int) -> bytes:
        self._send(b"R" + struct.pack("<HH", addr, n))
        if self._read(1) != b"R":
            raise HarnessDied("emulator harness protocol error: expected EEPROM data")
        (count,) = struct.unpack("<H", self._read(2))
        return self._read(count)

    # Stops the harness process.
    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self._in.write(b"Q")
                self._in.flush()
            except (BrokenPipeError, OSError, ValueError):
                pass
            try:
                self.proc.wait(timeout=2)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for f in (self._in, self._out, self._err):
            try:
                f.close()
            except OSError:
                pass
