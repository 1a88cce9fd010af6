"""Python end of the lockstep protocol (host/softgrip/emulator/harness/lockstep.h): drives one harness process."""
from __future__ import annotations

import os
import struct
import subprocess
import tempfile
from dataclasses import dataclass, field

from ..errors import SoftgripError

F_CPU = 16_000_000
ADC_UNIT_V = 100e-6
VREF_INDEX = 0xFE
CPU_DONE, CPU_CRASHED = 6, 7
_ADVANCE = struct.Struct("<cI")
_ANALOG = struct.Struct("<cBI")
_PORT_EVENT = struct.Struct("<QBB")
_PUMP_EVENT = struct.Struct("<QH")
_CYCLE = struct.Struct("<Q")
_BATCH = struct.Struct("<cIIBBBBBB5H4d")
_EVENT_SIZE = {0x50: 11, 0x4D: 11, 0x44: 9, 0x43: 2, 0x54: 2}   # bytes an event needs before it can be parsed


class HarnessDied(SoftgripError):
    """The harness process exited or broke the protocol (a simavr abort, a crashed native core)."""


@dataclass
class Step:
    """What one advance produced: output edges (cycle, kind, value), UART bytes, the cycle it ended at."""
    edges: list = field(default_factory=list)   # (cycle, 'A'|'C'|'B'|'M', value); 'M' value is duty 0..65535
    uart: bytearray = field(default_factory=bytearray)
    cycle: int = 0
    stopped: int = 0                            # CPU_DONE / CPU_CRASHED when the MCU stopped during the step
    plant: bytes = b""                          # a batch's 'Y' block: plant state and last sensor row (doubles)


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
        self._out = self.proc.stdout.fileno()
        self._in = self.proc.stdin.fileno()
        self._pending = bytearray()                 # commands without a reply, sent with the next one that has
        self._rbuf = bytearray()                    # reply bytes read but not parsed yet
        self._plant_bytes = 0                       # size of the 'Y' block the pending batch answers with
        self.cycle = 0

    # Queues command bytes; they go out in one write with the next command that expects a reply.
    def _send(self, data: bytes) -> None:
        self._pending += data

    # Writes the queued commands.
    def _flush(self) -> None:
        view = memoryview(self._pending)
        try:
            while view:
                view = view[os.write(self._in, view):]
        except OSError as exc:
            raise self._died() from exc
        finally:
            view.release()
        self._pending.clear()

    # Reads at least n reply bytes into the buffer (one read usually brings a whole reply).
    def _fill(self, n: int) -> None:
        while len(self._rbuf) < n:
            chunk = os.read(self._out, 1 << 16)
            if not chunk:
                raise self._died()
            self._rbuf += chunk

    # Takes exactly n reply bytes.
    def _read(self, n: int) -> bytes:
        self._fill(n)
        data = bytes(self._rbuf[:n])
        del self._rbuf[:n]
        return data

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

    def advance(self, cycles: int) -> Step:
        """Runs the MCU for `cycles` CPU cycles and collects what it did."""
        self._send(_ADVANCE.pack(b"A", cycles))
        return self._read_until_done()

    # Parses events until the 'D' that ends a command (the queued commands are sent first).
    def _read_until_done(self) -> Step:
        self._flush()
        step = Step()
        buf = self._rbuf
        pos = 0
        while True:
            if len(buf) < pos + 11:              # the longest event but 'T': top up so one check covers it
                del buf[:pos]
                pos = 0
                self._fill(_EVENT_SIZE.get(buf[0], 2) if buf else 1)
            op = buf[pos]
            if op == 0x50:                       # 'P' u64 cycle, u8 port, u8 level
                cyc, port, val = _PORT_EVENT.unpack_from(buf, pos + 1)
                step.edges.append((cyc, chr(port), val))
                pos += 11
            elif op == 0x54:                     # 'T' u8 n, n bytes
                n = buf[pos + 1]
                if len(buf) < pos + 2 + n:
                    del buf[:pos]
                    pos = 0
                    self._fill(2 + n)
                step.uart += buf[pos + 2:pos + 2 + n]
                pos += 2 + n
            elif op == 0x4D:                     # 'M' u64 cycle, u16 duty
                cyc, duty = _PUMP_EVENT.unpack_from(buf, pos + 1)
                step.edges.append((cyc, "M", duty))
                pos += 11
            elif op == 0x44:                     # 'D' u64 cycle
                step.cycle = self.cycle = _CYCLE.unpack_from(buf, pos + 1)[0]
                del buf[:pos + 9]
                return step
            elif op == 0x43:                     # 'C' u8 state
                step.stopped = buf[pos + 1]
                pos += 2
            elif op == 0x59:                     # 'Y' plant state and sensor row of a batch
                n = 1 + self._plant_bytes
                if len(buf) < pos + n:
                    del buf[:pos]
                    pos = 0
                    self._fill(n + 9)
                step.plant = bytes(buf[pos + 1:pos + n])
                pos += n
            else:
                raise HarnessDied(f"emulator harness protocol error: unexpected byte {bytes([op])!r}")

    def load_plant_kernel(self, path: str) -> None:
        """Loads the plant kernel's shared library (the one softgrip.plant.ckernel built) into the harness, for
        run_batch.
        """
        raw = os.fsencode(path)
        self._send(b"K" + struct.pack("<H", len(raw)) + raw)

    def run_batch(self, steps: int, step_cycles: int, n: int, channels: int, exhaust_pairs: bool, supply: bool,
                  valve_bits: int, exhaust_bits: int, pump: float, sense: tuple, sizes: tuple, arrays: bytes,
                  state_bytes: int, all_rows: bool = False) -> Step:
        """Runs `steps` steps of `step_cycles` cycles with the plant inside the harness ('L' in lockstep.h): after
        each step the plant kernel moves through the MCU's output edges and its sensors are fed back. `sense` is
        (vcc, v_min, v_max) V, `sizes` the layout's (NGP, NP, TABLE_N, NS, NGS), `arrays` the doubles GP, P, T, S,
        GS, sensor parameters and noise rows; the answer's `plant` holds `state_bytes` of S and GS, then the last
        step's (all_rows: every step's) end cycle and sensor row, 3n + 3 doubles each.
        """
        flags = (1 if exhaust_pairs else 0) | (2 if supply else 0) | (4 if all_rows else 0)
        self._send(_BATCH.pack(b"L", steps, step_cycles, n, channels, flags, valve_bits, exhaust_bits, 0, *sizes,
                               pump, *sense) + arrays)
        self._plant_bytes = state_bytes + (steps if all_rows else 1) * (3 * n + 3) * 8
        return self._read_until_done()

    def set_analog(self, index: int, volts: float) -> None:
        """Sets analog input `index` (0..15) to volts (V)."""
        self._send(_ANALOG.pack(b"V", index, max(0, int(round(volts / ADC_UNIT_V)))))

    def set_analogs(self, volts) -> None:
        """Sets several analog inputs at once: (index, volts) pairs, V."""
        pack, pending = _ANALOG.pack, self._pending
        for i, v in volts:
            pending += pack(b"V", i, max(0, int(round(v / ADC_UNIT_V))))

    def set_vref(self, volts: float) -> None:
        """Sets the ADC reference (AVCC), volts (V)."""
        self.set_analog(VREF_INDEX, volts)

    def uart_in(self, data: bytes) -> None:
        """Queues bytes from the host; the harness delivers them at the UART line rate."""
        for i in range(0, len(data), 65535):
            part = data[i:i + 65535]
            self._send(b"U" + struct.pack("<H", len(part)) + part)

    def set_estop(self, pressed: bool) -> None:
        """Sets the e-stop input (pressed = pulled low)."""
        self._send(b"E" + bytes([0 if pressed else 1]))

    def reset(self, mcusr: int = 2) -> Step:
        """Resets the MCU with the given MCUSR reset-cause bits (2 = external reset, as DTR does)."""
        self._send(b"X" + bytes([mcusr]))
        return self._read_until_done()

    def stats(self) -> HarnessStats:
        """Reads the harness counters."""
        self._send(b"S")
        self._flush()
        op = self._read(1)
        if op != b"S":
            raise HarnessDied(f"emulator harness protocol error: expected stats, got {op!r}")
        return HarnessStats(*struct.unpack("<QQQIIIIIII", self._read(52)))

    def eeprom_write(self, addr: int, data: bytes) -> None:
        """Writes EEPROM bytes at addr (kept across resets inside this harness process)."""
        self._send(b"W" + struct.pack("<HH", addr, len(data)) + bytes(data))

    def eeprom_read(self, addr: int, n: int) -> bytes:
        """Reads n EEPROM bytes from addr."""
        self._send(b"R" + struct.pack("<HH", addr, n))
        self._flush()
        if self._read(1) != b"R":
            raise HarnessDied("emulator harness protocol error: expected EEPROM data")
        (count,) = struct.unpack("<H", self._read(2))
        return self._read(count)

    def close(self) -> None:
        """Stops the harness process."""
        if self.proc.poll() is None:
            try:
                self._send(b"Q")
                self._flush()
            except SoftgripError:
                pass
            try:
                self.proc.wait(timeout=2)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for f in (self.proc.stdin, self.proc.stdout, self._err):
            try:
                f.close()
            except OSError:
                pass
