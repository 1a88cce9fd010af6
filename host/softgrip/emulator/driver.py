"""The lockstep loop: advance the MCU a step, replay its output edges through the plant, feed the sensors back."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..plant import Plant, ckernel, layout as L
from .lockstep import F_CPU, Harness, Step
from .pty_port import PtyPort

EXTRF = 0x02        # MCUSR bit of an external (RESET pin) reset: what the Mega's DTR auto-reset produces
SUPPLY_ADC = 4      # A4: optional supply-pressure sensor (also in harness/plant_loop.c)
ADC_REFERENCE = 5.0  # V, the Mega's AVCC: its own regulated 5 V, not the sensors' supply rail
BATCH_S = 0.05       # s of emulated time per harness batch when unpaced
PACED_BATCH_S = 0.004  # ... when paced: about the USB bridge's 4.1 ms packet timer, so the host sees the same grain
HOST_ACTIVE_S = 0.05   # single steps for this long (wall clock) after the host last sent bytes: replies come a step
                       # later, and a host's wall-clock timers (heartbeats) see the emulation at single-step speed


@dataclass
class DriverCounters:
    """Counters of the lockstep driver: steps, host bytes in and dropped, MCU bytes out, port opens, DTR resets, stop
    state.
    """
    steps: int = 0
    host_bytes_in: int = 0
    host_bytes_dropped: int = 0   # host bytes discarded while the host link is "lost" (fault injection)
    mcu_bytes_out: int = 0
    port_opens: int = 0           # programs opening the port (each open is not necessarily a reset)
    dtr_resets: int = 0           # resets by a rising DTR edge
    stopped: int = 0              # simavr cpu state when the MCU stopped (6 done, 7 crashed), else 0


class LockstepDriver:
    """Owns one harness, one plant and the pty; `step()` moves emulated time forward by `step_us`."""

    def __init__(self, harness: Harness, plant, channels: int, port: PtyPort | None,
                 step_us: float = 500.0, speed: float | None = 1.0, exhaust_pairs: bool = False):
        self.harness = harness
        self.plant = plant
        self.channels = channels
        self.port = port
        self.step_cycles = max(16, int(round(step_us * F_CPU / 1e6)))
        self.speed = speed                       # x real time; None = as fast as possible
        self.exhaust_pairs = exhaust_pairs       # 2/2 pairs: PORTC drives each channel's exhaust valve
        self.valves = [False] * channels
        self.exhaust = [False] * channels
        self._valve_bits = 0                     # the same commands as bit masks (bit c = channel c)
        self._exhaust_bits = 0
        self._all = (1 << channels) - 1
        # a Plant advances segment by segment without reading its sensors (hold_bits), read once per step; any
        # other plant object (a wrapper that watches every step) gets step() for every segment
        self._hold = plant.hold_bits if isinstance(plant, Plant) else None
        self._held = False                       # the plant moved since self.output was read
        self._kernel_in_harness = False          # the harness has loaded the plant kernel (batches)
        self.pump = 0.0
        self.led = False
        self.link_lost = False
        self.last_host_cycle = 0                 # cycle at which host bytes were last handed to the MCU
        self._host_wall = -math.inf              # time.monotonic() of that moment
        self.counters = DriverCounters()
        self.output = None
        self.history: list | None = None         # when a list, (cycle, kind, value) edges are appended
        self.trace: list | None = None           # when a list, (time s, true pressures Pa, angles rad) per step
        self._wall0 = time.monotonic()
        self._cycle0 = harness.cycle
        self.plant_step(1e-6)                    # sensors at rest before the first instruction
        self.read_plant()
        harness.set_vref(ADC_REFERENCE)
        self.feed_sensors()

    @property
    def emulated_time(self) -> float:
        """Emulated time since the MCU started, s (harness cycles / F_CPU)."""
        return self.harness.cycle / F_CPU

    def plant_step(self, dt: float) -> None:
        """Advances the plant by dt (s) with the current outputs held. The firmware's exhaust coil seals the finger when
        energised (a normally-open valve, venting when unpowered); the plant's exhaust flag means "exhaust path
        open", so a released coil is an open exhaust.
        """
        if self._hold is not None:
            self._hold(dt, self._valve_bits, self.pump, ~self._exhaust_bits & self._all if self.exhaust_pairs else None)
            self._held = True
            return
        exhaust = [not e for e in self.exhaust] if self.exhaust_pairs else None
        self.output = self.plant.step(dt, self.valves, self.pump, exhaust)

    def read_plant(self) -> None:
        """Reads the plant's sensors if it moved since the last read."""
        if self._held:
            self.output = self.plant.read()
            self._held = False

    def feed_sensors(self) -> None:
        """Writes the plant's sensor voltages (V) into the ADC inputs. The reference stays the board's AVCC: when the
        sensors' supply sags (plant.vcc) their ratiometric output shrinks against it, the gain error to detect.
        """
        out = self.output
        volts = list(enumerate(out.sensor_volts[:self.channels].tolist()))
        supply = getattr(out, "supply_volts", None)
        if supply is not None and not math.isnan(supply) and self.channels <= SUPPLY_ADC:
            volts.append((SUPPLY_ADC, float(supply)))
        self.harness.set_analogs(volts)

    def apply_edge(self, kind: str, value: int) -> None:
        """Applies one output edge from the harness to the held plant inputs (valve and exhaust coil bits, pump PWM
        0..65535 as duty 0..1, LED).
        """
        if kind == "A":
            self._valve_bits = value & self._all
            self.valves = [bool(value >> i & 1) for i in range(self.channels)]
        elif kind == "C":
            self._exhaust_bits = value & self._all
            self.exhaust = [bool(value >> i & 1) for i in range(self.channels)]
        elif kind == "M":
            self.pump = value / 65535.0
        elif kind == "B":
            self.led = bool(value & 0x80)

    def service_port(self) -> None:
        """Moves host bytes to the MCU and resets it on a rising DTR edge (the Mega's auto-reset capacitor)."""
        port = self.port
        if port is None:
            return
        was_open = port.is_open
        if port.poll_dtr():
            self.counters.dtr_resets += 1
            self.reset(EXTRF)
        if port.is_open and not was_open:
            self.counters.port_opens += 1
        data = port.read()
        if data:
            if self.link_lost:
                self.counters.host_bytes_dropped += len(data)
            else:
                self.counters.host_bytes_in += len(data)
                self.last_host_cycle = self.harness.cycle
                self._host_wall = time.monotonic()
                self.harness.uart_in(data)

    def reset(self, mcusr: int = EXTRF) -> None:
        """Resets the MCU with the given MCUSR cause bits (auto-reset on port open, or on request) and replays the
        resulting edges.
        """
        start = self.harness.cycle
        self._kernel_in_harness = False          # the native harness re-executes itself on a reset
        self.consume(self.harness.reset(mcusr), start)

    def consume(self, step: Step, start: int) -> None:
        """Replays a harness step from cycle `start` through the plant, split at every edge."""
        t = start
        for cyc, kind, value in step.edges:
            if cyc > t:
                self.plant_step((cyc - t) / F_CPU)
                t = cyc
            self.apply_edge(kind, value)
        if step.cycle > t:
            self.plant_step((step.cycle - t) / F_CPU)
        self.read_plant()
        self._take_mcu_output(step)

    # Records what the MCU did in a step or batch besides its edges' effect: the edge history, a stop, its UART bytes
    # (to the port at the step's end).
    def _take_mcu_output(self, step: Step) -> None:
        if self.history is not None:
            self.history.extend(step.edges)
        if step.stopped:
            self.counters.stopped = step.stopped
        if step.uart:
            self.counters.mcu_bytes_out += len(step.uart)
            if self.port is not None:
                self.port.write(step.uart, step.cycle / F_CPU)

    def step(self) -> None:
        """One lockstep step: host bytes in, MCU advance, plant replay, sensors out, pacing."""
        self.service_port()
        start = self.harness.cycle
        self.consume(self.harness.advance(self.step_cycles), start)
        self.feed_sensors()
        if self.port is not None:
            self.port.flush_due(self.harness.cycle / F_CPU)
        if self.trace is not None:
            self.trace.append((self.harness.cycle / F_CPU, self.output.pressure.copy(), self.output.angle.copy()))
        self.counters.steps += 1
        self._pace()

    def can_batch(self) -> bool:
        """True when steps can run as one harness batch: the plant is a Plant that the C kernel alone steps and reads
        (no effect or fault in Python).
        """
        return self._hold is not None and self.plant.kernel_only()

    def batch_steps(self, until_cycle: float = float("inf")) -> int:
        """Steps for the next run(): BATCH_S of emulated time (PACED_BATCH_S when paced), one step while the host is
        talking (it sent bytes within HOST_ACTIVE_S of wall time), and never past until_cycle (a waiter's wake-up).
        """
        if time.monotonic() - self._host_wall < HOST_ACTIVE_S:
            return 1
        cycle = self.harness.cycle
        steps = int((PACED_BATCH_S if self.speed else BATCH_S) * F_CPU) // self.step_cycles
        if until_cycle < math.inf:
            steps = min(steps, -(-int(until_cycle - cycle) // self.step_cycles))
        return max(1, steps)

    def run(self, steps: int) -> int:
        """Runs `steps` lockstep steps, as one harness batch when can_batch() (the plant kernel then runs inside the
        harness between the MCU's edges: the same arithmetic, the same sensor noise, one pipe round trip), else one
        ordinary step. Host bytes go in at the start; the MCU's bytes reach the port at the end. Returns the steps
        taken.
        """
        if steps < 2 or not self.can_batch():
            self.step()
            return 1
        self.service_port()
        plant, harness = self.plant, self.harness
        if not self._kernel_in_harness:
            harness.load_plant_kernel(str(ckernel.build()))
            self._kernel_in_harness = True
        sens, vcc, v_min, v_max, supply = plant.sense_inputs()
        arrays = np.concatenate([plant.GP, plant.P.ravel(), plant.T.ravel(), plant.S.ravel(), plant.GS, sens,
                                 plant.noise(steps).ravel()])
        state, n = plant.S.size + plant.GS.size, plant.n
        trace = self.trace
        step = harness.run_batch(steps, self.step_cycles, n, self.channels, self.exhaust_pairs, supply,
                                 self._valve_bits, self._exhaust_bits, min(max(self.pump, 0.0), 1.0),
                                 (vcc, v_min, v_max), (L.NGP, L.NP, L.TABLE_N, L.NS, L.NGS), arrays.tobytes(),
                                 8 * state, all_rows=trace is not None)
        for _, kind, value in step.edges:
            self.apply_edge(kind, value)
        block = np.frombuffer(step.plant, dtype=np.float64)
        plant.S[...] = block[:plant.S.size].reshape(plant.S.shape)
        plant.GS[...] = block[plant.S.size:state]
        rows = block[state:].reshape(-1, 3 * n + 3)   # per row: end cycle, then the sensor row
        self.output = plant.output_from(rows[-1, 1:].copy(), vcc)
        if trace is not None:
            trace.extend((r[0] / F_CPU, r[1 + n:1 + 2 * n].copy(), r[1 + 2 * n:1 + 3 * n].copy()) for r in rows)
        self._held = False
        self._take_mcu_output(step)
        if self.port is not None:
            self.port.flush_due(step.cycle / F_CPU)
        self.counters.steps += steps
        self._pace()
        return steps

    # Sleeps while the emulation is ahead of its pace (speed x real time) by more than 2 ms.
    def _pace(self) -> None:
        if self.speed:
            ahead = (self.harness.cycle - self._cycle0) / F_CPU / self.speed - (time.monotonic() - self._wall0)
            if ahead > 0.002:
                time.sleep(ahead)

    def run_for(self, seconds: float) -> None:
        """Runs steps until `seconds` s of emulated time have passed."""
        end = self.harness.cycle + int(seconds * F_CPU)
        while self.harness.cycle < end:
            self.step()

    def repace(self) -> None:
        """Restarts the wall-clock pacing reference (after a pause, or when the speed changes)."""
        self._wall0 = time.monotonic()
        self._cycle0 = self.harness.cycle
