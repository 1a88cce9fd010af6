"""The emulated board: a harness (simavr or native core) in lockstep with the plant, behind a pty."""
from __future__ import annotations

import collections
import math
import os
import tempfile
import threading
import time
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path

from ..errors import SoftgripError
from . import backends
from .driver import EXTRF, LockstepDriver
from .faults import EMULATOR_FAULTS, FAULTS, FaultSpec, parse_fault
from .lockstep import F_CPU, Harness
from .pty_port import PtyPort

TICK_CYCLES = F_CPU // 1000          # the firmware's 1 kHz control tick
TICK_BUDGET = TICK_CYCLES // 4       # 25 % of the tick: the firmware issue's budget


@dataclass
class EmulatorStats:
    """Figures of an emulation run: emulated and wall time (s), speed (x real time), tick cost (CPU cycles) and load,
    UART and port counters.
    """
    backend: str
    emulated_s: float
    wall_s: float
    speed: float                 # emulated seconds per wall second since start
    ticks: int
    tick_mean_cycles: float      # from the GPIOR0 marker (avr backend; 0 on native)
    tick_max_cycles: int
    cpu_load: float              # tick cycles / elapsed cycles since start
    rx_overruns: int             # host bytes the firmware's UART lost (emulated USART overrun)
    uart_cycles_per_byte: int
    host_bytes_in: int
    host_bytes_dropped: int      # dropped on purpose: link_lost fault
    mcu_bytes_out: int
    port_bytes_dropped: int      # MCU bytes discarded because no program had the port open
    port_opens: int
    dtr_resets: int              # auto-resets: rising DTR edges (an open after a close with HUPCL, a B0 pulse)
    resets: int
    stopped: int


def parse_speed(speed) -> float | None:
    """Parses "realtime", "max" or a factor like "4" / 4.0 into x-real-time (None = unpaced)."""
    if speed in (None, "max"):
        return None
    if speed == "realtime":
        return 1.0
    try:
        value = float(speed)
    except (TypeError, ValueError):
        raise SoftgripError(f"speed must be realtime, max or a factor, not {speed!r}") from None
    if value <= 0:
        raise SoftgripError("speed factor must be positive")
    return value


def make_plant(plant_config=None):
    """Builds the default plant (softgrip.plant) from a config object, a TOML path or None (the paper's rig)."""
    import tomllib

    from ..plant import Plant, PlantConfig
    try:
        if plant_config is None:
            cfg = PlantConfig()
        elif isinstance(plant_config, (str, Path)):
            cfg = PlantConfig.load(str(plant_config))
        else:
            cfg = plant_config
        return Plant(cfg)
    except (OSError, ValueError, TypeError, KeyError, tomllib.TOMLDecodeError) as exc:
        where = f" {plant_config}" if isinstance(plant_config, (str, Path)) else ""
        raise SoftgripError(f"plant config{where}: {exc}".splitlines()[0]) from None


def plant_channels(plant) -> int:
    """Number of channels of a plant (its channels attribute, or its config's, as a count or a sequence)."""
    for obj in (plant, getattr(plant, "config", None), getattr(plant, "cfg", None)):
        if obj is None:
            continue
        for attr in ("n_channels", "n_ch", "channels"):
            value = getattr(obj, attr, None)
            if isinstance(value, int):
                return value
            if value is not None and hasattr(value, "__len__"):
                return len(value)
    raise SoftgripError("cannot tell how many channels the plant has")


def plant_has_exhaust_pairs(plant) -> bool:
    """True when the plant models 2/2 valve pairs (a supply and an exhaust valve per channel)."""
    valve = getattr(getattr(plant, "config", None), "valve", None)
    return getattr(valve, "kind", "3/2") == "2/2"


class Emulator:
    """One emulated board. Use as a context manager; `port` is the pty path to hand to the host."""

    def __init__(self, backend: str | None = None, speed="realtime", plant_config=None, plant=None,
                 faults=(), link: str | None = None, bootloader: bool = False, firmware: str | Path | None = None,
                 step_us: float = 1000.0, channels: int | None = None, preload: bool = True):
        self.backend = backend or backends.default_backend()
        self.speed = parse_speed(speed)
        self._plant_config = plant_config
        self.plant = plant
        self._faults = [f if isinstance(f, FaultSpec) else parse_fault(f) for f in faults]
        self._link = link
        self._bootloader = bootloader
        self._firmware = Path(firmware) if firmware else None
        self._step_us = step_us
        self._channels = channels
        self._preload = preload                  # bootloader mode: start with the firmware already in flash
        self._commands: collections.deque = collections.deque()   # (fn, future) to run between two steps
        self._wake = threading.Event()           # set by the driver thread once the cycle reaches _wake_cycle
        self._wake_cycle = math.inf
        self._stop = threading.Event()
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None
        self._eeprom_file: Path | None = None
        self.harness: Harness | None = None
        self.driver: LockstepDriver | None = None
        self.pty: PtyPort | None = None

    # ------------------------------------------------------------------ life cycle
    def start(self) -> "Emulator":
        """Starts the harness, the pty and the driver thread (building the plant if none was given); returns self."""
        if self.plant is None:
            self.plant = make_plant(self._plant_config)
        channels = self._channels or plant_channels(self.plant)
        if self.backend == "native":
            fd, name = tempfile.mkstemp(prefix="softgrip-eeprom-", suffix=".bin")
            os.close(fd)
            self._eeprom_file = Path(name)
        argv = backends.harness_command(self.backend, self._firmware, self._bootloader, self._eeprom_file,
                                        self._preload)
        self.harness = Harness(argv)
        try:
            self.pty = PtyPort(self._link)
            self.driver = LockstepDriver(self.harness, self.plant, channels, self.pty, self._step_us, self.speed,
                                         exhaust_pairs=plant_has_exhaust_pairs(self.plant))
            for f in self._faults:
                self._apply_fault(f)
        except BaseException:
            self.close()
            raise
        self._wall0 = time.monotonic()
        self._thread = threading.Thread(target=self._run, name="softgrip-emulator", daemon=True)
        self._thread.start()
        return self

    def __enter__(self) -> "Emulator":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def port(self) -> str:
        """The pty path the host opens as the board's serial port."""
        return self.pty.path

    @property
    def channels(self) -> int:
        """Number of emulated channels."""
        return self.driver.channels

    # The driver loop: run queued calls between steps, run a batch of steps, wake waiters whose time has come,
    # repeat.
    def _run(self) -> None:
        commands, driver, harness = self._commands, self.driver, self.harness
        try:
            while not self._stop.is_set():
                while commands:
                    fn, fut = commands.popleft()
                    try:
                        fut.set_result(fn())
                    except BaseException as exc:  # noqa: BLE001 - handed to the caller
                        fut.set_exception(exc)
                driver.run(driver.batch_steps(self._wake_cycle))
                if harness.cycle >= self._wake_cycle:
                    self._wake_cycle = math.inf
                    self._wake.set()
        except BaseException as exc:  # noqa: BLE001 - reported by the next API call
            self._error = exc
            self._wake.set()
            while commands:
                _, fut = commands.popleft()
                fut.set_exception(SoftgripError(f"emulator stopped: {exc}"))

    def call(self, fn, timeout: float = 30.0):
        """Runs fn() in the driver thread between two steps and returns its result, waiting at most timeout (s)."""
        self.raise_if_failed()
        if self._thread is None or not self._thread.is_alive():
            return fn()
        fut: Future = Future()
        self._commands.append((fn, fut))
        return fut.result(timeout)

    def raise_if_failed(self) -> None:
        """Re-raises an error that stopped the driver thread (a harness abort fails the caller, not the suite)."""
        if self._error is not None:
            raise SoftgripError(f"emulator stopped: {self._error}") from self._error

    def close(self) -> None:
        """Stops the driver thread and the harness, closes the pty and removes the temporary EEPROM file."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10)
        if self.harness is not None:
            self.harness.close()
        if self.pty is not None:
            self.pty.close()
        if self._eeprom_file is not None:
            self._eeprom_file.unlink(missing_ok=True)

    # ------------------------------------------------------------------ control
    def _apply_fault(self, f: FaultSpec) -> None:
        if f.name == "link_lost":
            self.driver.link_lost = True
            return
        try:
            self.plant.inject_fault(f.name, channel=f.channel, **f.params)   # the plant numbers channels from 1
        except ValueError as exc:
            raise SoftgripError(f"fault {f.name}: {exc}") from None

    def inject_fault(self, name: str, channel: int | None = None, **params) -> None:
        """Injects a fault: a plant fault (sensor_open, leak, ...; parameters in SI units) or link_lost. Channels are
        numbered from 1.
        """
        if name not in FAULTS:
            raise SoftgripError(f"unknown fault {name!r}; known: {', '.join(FAULTS)}")
        self.call(lambda: self._apply_fault(FaultSpec(name, channel, params)))

    def clear_faults(self) -> None:
        """Removes every injected fault (plant faults and link_lost)."""
        def clear():
            self.driver.link_lost = False
            self.plant.clear_faults()
        self.call(clear)

    def set_estop(self, pressed: bool) -> None:
        """Presses (True) or releases the e-stop input."""
        self.call(lambda: self.harness.set_estop(pressed))

    def reset(self, mcusr: int = EXTRF) -> None:
        """Resets the MCU like the RESET pin (MCUSR = EXTRF by default)."""
        self.call(lambda: self.driver.reset(mcusr))

    def eeprom_read(self, addr: int, n: int) -> bytes:
        """Reads n EEPROM bytes from addr of the emulated board."""
        return self.call(lambda: self.harness.eeprom_read(addr, n))

    def eeprom_write(self, addr: int, data: bytes) -> None:
        """Writes EEPROM bytes at addr of the emulated board (e.g. to corrupt the settings block)."""
        self.call(lambda: self.harness.eeprom_write(addr, data))

    def set_speed(self, speed) -> None:
        """Changes the pacing: "realtime", "max" or a factor (x real time)."""
        value = parse_speed(speed)

        def apply():
            self.driver.speed = value
            self.driver.repace()
        self.call(apply)

    @property
    def emulated_time(self) -> float:
        """Emulated seconds since the harness started, s."""
        return self.harness.cycle / F_CPU

    def wait_emulated(self, seconds: float, timeout: float = 120.0) -> None:
        """Blocks until the emulation has advanced `seconds` s of emulated time (woken by the driver thread);
        SoftgripError after timeout s of wall time.
        """
        end = self.harness.cycle + int(round(seconds * F_CPU))
        deadline = time.monotonic() + timeout
        while self.harness.cycle < end:
            self.raise_if_failed()
            if time.monotonic() > deadline:
                raise SoftgripError(f"emulation did not advance {seconds:g} s within {timeout:g} s")
            self._wake.clear()
            self._wake_cycle = min(self._wake_cycle, end)
            if self.harness.cycle >= end:
                break
            self._wake.wait(0.05)

    def start_recording(self) -> None:
        """Records every output edge (cycle, kind, value) until stop_recording()."""
        self.call(lambda: setattr(self.driver, "history", []))

    def stop_recording(self) -> list:
        """Returns the recorded edges and stops recording."""
        def take():
            h, self.driver.history = self.driver.history or [], None
            return h
        return self.call(take)

    def start_trace(self) -> None:
        """Records the plant's true pressures (Pa gauge) and bending angles (rad) per channel after every step until
        stop_trace().
        """
        self.call(lambda: setattr(self.driver, "trace", []))

    def stop_trace(self, angles: bool = False):
        """Returns (times (N,) s, pressures (N, n_ch) Pa gauge), with angles: (times, pressures, angles (N, n_ch)
        rad), recorded since start_trace(), and stops recording.
        """
        import numpy as np

        def take():
            tr, self.driver.trace = self.driver.trace or [], None
            return tr
        tr = self.call(take)
        n = self.channels
        times = np.array([r[0] for r in tr]) if tr else np.zeros(0)
        pressures = np.array([r[1] for r in tr]) if tr else np.zeros((0, n))
        if not angles:
            return times, pressures
        return times, pressures, (np.array([r[2] for r in tr]) if tr else np.zeros((0, n)))

    def stats(self) -> EmulatorStats:
        """Emulation figures: tick cost and CPU load, speed, UART and port counters."""
        s = self.call(self.harness.stats)
        c = self.driver.counters
        wall = time.monotonic() - self._wall0
        emu = s.cycle / F_CPU
        return EmulatorStats(
            backend=self.backend, emulated_s=emu, wall_s=wall, speed=emu / wall if wall > 0 else 0.0,
            ticks=s.ticks, tick_mean_cycles=s.tick_sum / s.ticks if s.ticks else 0.0, tick_max_cycles=s.tick_max,
            cpu_load=s.tick_sum / s.cycle if s.cycle else 0.0, rx_overruns=s.rx_overruns,
            uart_cycles_per_byte=s.uart_cycles_per_byte, host_bytes_in=c.host_bytes_in,
            host_bytes_dropped=c.host_bytes_dropped, mcu_bytes_out=c.mcu_bytes_out,
            port_bytes_dropped=self.pty.dropped, port_opens=c.port_opens, dtr_resets=c.dtr_resets, resets=s.resets, stopped=c.stopped)


__all__ = ["Emulator", "EmulatorStats", "EMULATOR_FAULTS", "FAULTS", "TICK_BUDGET", "TICK_CYCLES"]
