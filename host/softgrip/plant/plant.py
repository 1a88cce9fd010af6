"""The simulated plant: pump, per-channel valves, tubes, fingers and sensors, stepped in time.

    plant = Plant(PlantConfig())
    out = plant.step(dt, valves, pump, exhaust=None)   # commands held over dt
    logs = plant.replay(t, valves, pump)               # batch, one C call

Time stepping runs in the C kernel (kernel.c, built on first use) or, without a compiler, in the
pure-Python reference (reference.py) that does the same arithmetic.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import ckernel, layout as L, reference
from .config import GAMMA_AIR, RHO_ANR, R_AIR, PlantConfig
from .faults import make_fault
from .mechanics import bounded_angle, equivalent_bending_stiffness, geometry_arrays, volume_per_radian


_POOL_ROWS = 1024


@dataclass
class PlantOutput:
    """What the plant shows at one instant: sensor outputs (V), true pressures (Pa gauge), angles (rad), supply (V, Pa
    gauge), sensor supply (V), time (s).
    """
    sensor_volts: np.ndarray     # (n_ch,) V, sensor outputs
    pressure: np.ndarray         # (n_ch,) Pa gauge, true chamber pressure
    angle: np.ndarray            # (n_ch,) rad, bending angle
    supply_volts: float          # V, supply sensor (nan when none is fitted)
    supply_pressure: float       # Pa gauge, true supply pressure
    vcc: float                   # V, sensor supply
    time: float = 0.0            # s since the plant was built


def angle_table(cfg: PlantConfig) -> np.ndarray:
    """Quasi-static angle table (rad) at TABLE_N pressures 0..table_pressure (Pa gauge) for one channel config, held at
    the self-contact angle above the pressure where the finger first touches itself.
    """
    p = np.linspace(0.0, cfg.mechanics.table_pressure, L.TABLE_N)
    g = {k: v[0] for k, v in geometry_arrays(cfg.finger).items()}
    return np.asarray(bounded_angle(g, p, cfg.law(), cfg.mechanics.calibration)[0], dtype=float)


def natural_frequency(cfg: PlantConfig) -> float:
    """First bending-mode angular frequency (rad/s) of the finger as a uniform cantilever."""
    f = cfg.finger
    ei = equivalent_bending_stiffness(f, cfg.law(), cfg.mechanics.calibration)
    solid = f.width * f.height * f.length - f.n_airbags * f.airbag_volume   # grooves ignored: a small over-estimate of mass
    mu = cfg.mechanics.density * solid / f.length
    return 1.875 ** 2 * math.sqrt(ei / (mu * f.length ** 4))


class Plant:
    """The simulated rig: per-channel valves, tubes, fingers and sensors on one supply, stepped by the C kernel or the
    Python reference.
    """
    def __init__(self, config: PlantConfig | None = None, kernel: str = "auto"):
        self.config = (config or PlantConfig()).validate()
        self.n = int(self.config.channels)
        self._lib = None if kernel == "python" else ckernel.load()
        if kernel == "c" and self._lib is None:
            raise RuntimeError("no C compiler found for the plant kernel")
        self.kernel = "c" if self._lib is not None else "python"
        self.effects: list = []
        self._faults: list = []
        self._rng = np.random.default_rng(self.config.seed)
        self._table_cache: dict = {}
        self.rebuild()
        self.reset()

    def rebuild(self) -> None:
        """Recomputes the kernel parameters from the config, faults and effects (call after changing any of them)."""
        cfg = self.config
        chans = [cfg.for_channel(c) for c in range(self.n)]
        self._tube_factor = np.ones(self.n)
        self._stuck = np.full(self.n, -1.0)
        self._pump_factor = 1.0
        self._vcc_factor = 1.0
        for e in self._faults + self.effects:
            if hasattr(e, "configure"):
                e.configure(self, chans)
        self.channel_configs = chans
        P = np.zeros((self.n, L.NP))
        T = np.zeros((self.n, L.TABLE_N))
        for c, cc in enumerate(chans):
            tube_c = cc.tube.conductance * self._tube_factor[c]
            P[c, L.C_SUP] = _series(cc.valve.conductance, tube_c)
            P[c, L.B_SUP] = cc.valve.critical_ratio
            P[c, L.C_VENT] = _series(cc.valve.exhaust_conductance, tube_c) if cc.valve.kind == "3/2" else 0.0
            P[c, L.B_VENT] = cc.valve.exhaust_critical_ratio
            P[c, L.C_EXH] = _series(cc.exhaust_valve.conductance, tube_c)
            P[c, L.B_EXH] = cc.exhaust_valve.critical_ratio
            P[c, L.C_LEAK] = cc.chamber.leak_conductance
            P[c, L.LAM_LEAK] = cc.chamber.laminar_leak
            P[c, L.B_LEAK] = cc.chamber.leak_critical_ratio
            P[c, L.D_ON], P[c, L.D_OFF] = cc.valve.delay_on, cc.valve.delay_off
            P[c, L.DX_ON], P[c, L.DX_OFF] = cc.exhaust_valve.delay_on, cc.exhaust_valve.delay_off
            f = cc.finger
            P[c, L.V0] = f.n_airbags * f.airbag_volume + cc.chamber.dead_volume + cc.tube.volume
            P[c, L.DV_DTH] = volume_per_radian(f)
            P[c, L.DV_DP] = cc.chamber.wall_compliance
            key = (f, tuple(sorted(cc.material.items(), key=lambda kv: kv[0])), cc.mechanics.calibration,
                   cc.mechanics.table_pressure, cc.mechanics.density)
            if key not in self._table_cache:
                self._table_cache[key] = (angle_table(cc), natural_frequency(cc))
            T[c], P[c, L.WN] = self._table_cache[key]
            P[c, L.ZETA] = cc.mechanics.damping_ratio
            P[c, L.STUCK_SUP] = self._stuck[c]
            P[c, L.STUCK_EXH] = -1.0
            P[c, L.TABLE_DP] = cc.mechanics.table_pressure / (L.TABLE_N - 1)
            ch = cc.chamber
            P[c, L.K_CH] = ch.polytropic_index
            P[c, L.K_FAST] = ch.fast_index or ch.polytropic_index
            P[c, L.HEAT] = ch.thermal_rate
            P[c, L.LAW] = 1.0 if ch.law == "energy" else 0.0
            P[c, L.HA] = ch.wall_heat_transfer
        gp = np.zeros(L.NGP)
        gp[L.G_PATM] = cfg.p_atm
        gp[L.G_K] = cfg.chamber.polytropic_index
        gp[L.G_RHO_A] = cfg.p_atm / (R_AIR * cfg.temperature)
        gp[L.G_RHO_ANR] = RHO_ANR
        gp[L.G_QFREE] = cfg.pump.free_flow
        gp[L.G_PMAX] = cfg.pump.max_pressure
        gp[L.G_PUMP_SCALE] = self._pump_factor
        gp[L.G_VS] = cfg.pump.supply_volume
        gp[L.G_HMAX] = cfg.max_substep
        gp[L.G_TAU] = max(cfg.sensor.time_constant, 1e-9)
        gp[L.G_RLAM] = 0.995
        gp[L.G_CV] = R_AIR / (GAMMA_AIR - 1.0)
        gp[L.G_GAMMA] = GAMMA_AIR
        sup = cfg.supply
        gp[L.G_SUP_KIND] = 1.0 if sup.kind == "regulated" else 0.0
        gp[L.G_SET] = sup.set_pressure
        gp[L.G_FLOW_LIM] = RHO_ANR * sup.flow_limit
        gp[L.G_DROOP] = sup.droop / RHO_ANR
        gp[L.G_REG_TAU] = sup.response_time
        gp[L.G_SPIN_TAU] = cfg.pump.spinup_time
        sens = [cc.sensor for cc in chans]
        self._sensor_offset = np.array([sc.offset for sc in sens])
        self._sensor_gain = np.array([sc.gain for sc in sens])
        self._sensor_noise = np.array([sc.noise for sc in sens])
        self._sens = np.concatenate([self._sensor_offset, self._sensor_gain, self._sensor_noise])
        self._z = np.empty(self.n + 1)           # the sensor noise of one read (the last: the supply sensor)
        self._sens_ptrs = (self._sens.ctypes.data, self._z.ctypes.data)
        # read() hands out rows of a block allocated _POOL_ROWS at a time (each output owns its row: a fresh block
        # when this one is used up), so a read needs no allocation and no address look-up of its own
        self._pool, self._pool_addr, self._pool_next = np.empty((0, 3 * self.n + 2)), 0, 0
        self.P, self.T, self.GP = np.ascontiguousarray(P), np.ascontiguousarray(T), gp
        self._index_effects()
        if hasattr(self, "S"):
            self._cache_pointers()

    def reset(self) -> None:
        """Back to rest: atmospheric chambers at the wall temperature, fingers straight, valves de-energised, the pump
        stopped and its supply at atmosphere, or a regulated supply already at its set pressure.
        """
        gp = self.GP
        rho_a = gp[L.G_RHO_A]
        self.S = np.zeros((self.n, L.NS))
        self.S[:, L.S_M] = rho_a * self.P[:, L.V0]
        self.S[:, L.S_TR] = 1.0
        self.GS = np.zeros(L.NGS)
        self.GS[L.GS_MS] = rho_a * gp[L.G_VS]
        if gp[L.G_SUP_KIND] > 0.5:
            self.GS[L.GS_PREG] = gp[L.G_SET]
            self.GS[L.GS_MS] *= ((gp[L.G_SET] + gp[L.G_PATM]) / gp[L.G_PATM]) ** (1.0 / gp[L.G_K])
        self._cache_pointers()

    @property
    def time(self) -> float:
        """Simulated time since the plant was built, s."""
        return float(self.GS[L.GS_T])

    @property
    def state(self) -> dict:
        """The kernel state arrays: per-channel rows and the global row (layout in softgrip.plant.layout)."""
        return {"channels": self.S, "global": self.GS}

    def air_mass(self) -> float:
        """Air mass (kg) now in the supply and the channels."""
        return float(self.GS[L.GS_MS] + self.S[:, L.S_M].sum())

    def supply_pressure(self) -> float:
        """Supply-node pressure now, Pa gauge (from its air mass by the global polytropic law)."""
        return float(self.GP[L.G_PATM] * (self.GS[L.GS_MS] / (self.GP[L.G_VS] * self.GP[L.G_RHO_A])) ** self.GP[L.G_K]
                     - self.GP[L.G_PATM])

    def step(self, dt: float, valves, pump: float, exhaust=None) -> PlantOutput:
        """Advances the plant by dt (s) with the valve/pump commands held constant; returns the outputs."""
        self.hold(dt, valves, pump, exhaust)
        return self.read()

    def hold(self, dt: float, valves, pump: float, exhaust=None) -> None:
        """Advances the plant by dt (s) with the commands held, without reading the sensors: step() is hold() then
        read(). valves, exhaust: one bool per channel (exhaust None: no exhaust valves); pump duty 0..1.
        """
        if self._effects_key != self._effects_now():
            self._index_effects()
        if not self._commanders and self._lib is not None:
            self.hold_bits(dt, _bits(valves, self.n), pump, None if exhaust is None else _bits(exhaust, self.n))
            return
        v = np.ascontiguousarray(np.asarray(valves, dtype=bool).reshape(self.n), dtype=np.uint8)
        x = None if exhaust is None else np.ascontiguousarray(np.asarray(exhaust, dtype=bool).reshape(self.n),
                                                               dtype=np.uint8)
        pump = min(max(float(pump), 0.0), 1.0)
        for e in self._commanders:
            vb, pump, xb = e.command(self, dt, v.astype(bool), pump, None if x is None else x.astype(bool))
            v = np.ascontiguousarray(vb, dtype=np.uint8)
            x = None if xb is None else np.ascontiguousarray(xb, dtype=np.uint8)
        if dt > 0:
            if self._lib is not None:
                self._lib.sg_step(self.n, float(dt), v.ctypes.data, None if x is None else x.ctypes.data, pump,
                                  self.GP, self.P, self.T, self.S, self.GS)
            else:
                self._python_step(dt, v, x, pump)
        for e in self._observers:
            e.state(self, dt)

    def hold_bits(self, dt: float, valve_bits: int, pump: float, exhaust_bits: int | None = None) -> None:
        """hold() over dt (s) with the commands as bit masks (bit c = channel c; exhaust_bits None: no exhaust valves)
        and pump duty 0..1: the lockstep driver's per-edge call, one C call with plain numbers when no effect alters
        the commands.
        """
        if self._effects_key != self._effects_now():
            self._index_effects()
        if self._commanders or self._lib is None:
            bits = range(self.n)
            self.hold(dt, [bool(valve_bits >> c & 1) for c in bits], pump,
                      None if exhaust_bits is None else [bool(exhaust_bits >> c & 1) for c in bits])
            return
        if dt > 0:
            arrays = self._ptr_arrays
            if (self.S is not arrays[3] or self.GS is not arrays[4] or self.P is not arrays[1] or self.T is not arrays[2]
                    or self.GP is not arrays[0]):
                self._cache_pointers()
            gp, p, t, s, gs = self._ptrs
            self._lib.sg_step_bits(self.n, float(dt), valve_bits, -1 if exhaust_bits is None else exhaust_bits,
                                   min(max(float(pump), 0.0), 1.0), gp, p, t, s, gs)
        for e in self._observers:
            e.state(self, dt)

    # The effects by hook, so a step visits only those that act (re-indexed when the lists change).
    def _index_effects(self) -> None:
        self._commanders = [e for e in self.effects if hasattr(e, "command")]
        self._observers = [e for e in self.effects if hasattr(e, "state")]
        self._outputters = [e for e in self._faults + self.effects if hasattr(e, "output")]
        self._effects_key = self._effects_now()

    def _effects_now(self) -> tuple:
        return id(self.effects), len(self.effects), id(self._faults), len(self._faults)

    # Addresses of the kernel arrays for hold_bits (refreshed when an array is replaced).
    def _cache_pointers(self) -> None:
        self._ptr_arrays = (self.GP, self.P, self.T, self.S, self.GS)
        for a, size in zip(self._ptr_arrays, (L.NGP, self.n * L.NP, self.n * L.TABLE_N, self.n * L.NS, L.NGS)):
            if a.dtype != np.float64 or not a.flags.c_contiguous or a.size != size:
                raise ValueError("plant arrays must stay C-contiguous float64 of their layout's size")
        self._ptrs = tuple(a.ctypes.data for a in self._ptr_arrays)

    def read(self) -> PlantOutput:
        """The sensor outputs now (draws fresh sensor noise)."""
        if self._effects_key != self._effects_now():
            self._index_effects()
        if self._lib is None:
            S = self.S
            return self._output(S[:, L.S_PLAG].copy(), S[:, L.S_P].copy(), S[:, L.S_TH].copy(), self.supply_pressure())
        arrays = self._ptr_arrays
        if (self.S is not arrays[3] or self.GS is not arrays[4] or self.GP is not arrays[0]):
            self._cache_pointers()
        _, vcc, v_min, v_max, supply = self.sense_inputs()
        n = self.n
        self._rng.standard_normal(out=self._z if supply else self._z[:n])
        row = self._pool_next
        if row >= len(self._pool):
            self._pool = np.empty((_POOL_ROWS, 3 * n + 2))
            self._pool_addr, row = self._pool.ctypes.data, 0
        self._pool_next = row + 1
        gp, _, _, s, gs = self._ptrs
        self._lib.sg_sense(n, gp, s, gs, self._sens_ptrs[0], vcc, v_min, v_max, self._sens_ptrs[1], supply,
                           self._pool_addr + row * (3 * n + 2) * 8)
        return self.output_from(self._pool[row], vcc)

    def sense_inputs(self) -> tuple:
        """What the kernel's sensor model (sg_sense) takes besides the state: per-channel offset, gain and noise (3n,
        V/V, V/(V Pa), V), the sensor supply vcc, the output clip limits v_min and v_max (V), and whether a supply
        sensor is fitted.
        """
        sc = self.config.sensor
        vcc = sc.vcc * self._vcc_factor
        return self._sens, vcc, sc.v_min, vcc - sc.v_max_margin, bool(sc.supply_sensor)

    def noise(self, reads: int) -> np.ndarray:
        """The standard normals the next `reads` calls of read() would draw, one row each, in the same order from the
        same generator (rows of n + 1: the last column is the supply sensor's, zero when none is fitted).
        """
        z = np.zeros((reads, self.n + 1))
        if self.sense_inputs()[4]:
            self._rng.standard_normal(out=z)
        else:
            z[:, :self.n] = self._rng.standard_normal((reads, self.n))
        return z

    def kernel_only(self) -> bool:
        """True when the C kernel alone makes every step and every reading: no effect or fault alters the commands,
        watches the steps or changes the outputs (what lets another process run the kernel on this plant's arrays).
        """
        if self._effects_key != self._effects_now():
            self._index_effects()
        return self._lib is not None and not (self._commanders or self._observers or self._outputters)

    def output_from(self, row: np.ndarray, vcc: float) -> PlantOutput:
        """The PlantOutput of one sg_sense row (3n + 2: sensor volts, pressures, angles, supply pressure, supply
        volts) at sensor supply vcc (V), now, after the outputting effects.
        """
        n = self.n
        res = PlantOutput(row[:n], row[n:2 * n], row[2 * n:3 * n], float(row[3 * n + 1]), float(row[3 * n]), float(vcc),
                          self.time)
        for e in self._outputters:
            res = e.output(self, res)
        return res

    def _python_step(self, dt, v, x, pump):
        S, GS = self.S.tolist(), self.GS.tolist()
        reference.step(self.n, float(dt), v.tolist(), None if x is None else x.tolist(), pump, self.GP.tolist(),
                       self.P.tolist(), self.T.tolist(), S, GS)
        self.S[:] = S
        self.GS[:] = GS

    # Sensor model on the lagged pressures plus faults and output effects.
    def _output(self, plag, p, theta, ps) -> PlantOutput:
        sc = self.config.sensor
        vcc = sc.vcc * self._vcc_factor
        volts = vcc * (self._sensor_offset + self._sensor_gain * plag)
        volts += self._rng.standard_normal(self.n) * self._sensor_noise
        np.minimum(np.maximum(volts, sc.v_min, out=volts), vcc - sc.v_max_margin, out=volts)
        supply_volts = float("nan")
        if sc.supply_sensor:
            supply_volts = min(max(vcc * (self._sensor_offset[0] + self._sensor_gain[0] * ps)
                                   + self._rng.normal(0.0, self._sensor_noise[0]), sc.v_min),
                               vcc - sc.v_max_margin)
        out = PlantOutput(volts, p, theta, supply_volts, float(ps), float(vcc), self.time)
        for e in self._outputters:
            out = e.output(self, out)
        return out

    def replay(self, t, valves, pump, exhaust=None) -> dict:
        """Replays logged inputs: t (N,) times (s) of each command row, valves (N, n_ch), pump (N,) duty 0..1, exhaust
        (N, n_ch). Row i is held from t[i] to t[i+1] (the last row for the median step). Returns arrays of the
        outputs at the end of each row's interval: time (s), sensor_volts (V), pressure (Pa gauge), angle (rad),
        supply_pressure (Pa gauge), supply_volts (V), vcc (V).
        """
        t = np.asarray(t, dtype=float)
        n_steps = len(t)
        valves = np.ascontiguousarray(np.asarray(valves, dtype=bool).reshape(n_steps, self.n), dtype=np.uint8)
        pump = np.ascontiguousarray(np.clip(np.broadcast_to(np.asarray(pump, dtype=float), (n_steps,)), 0, 1))
        ex = None if exhaust is None else np.ascontiguousarray(
            np.asarray(exhaust, dtype=bool).reshape(n_steps, self.n), dtype=np.uint8)
        dts = replay_step_lengths(t)
        if np.any(dts < 0):
            raise ValueError("replay times must not decrease")
        per_step = any(hasattr(e, "command") or hasattr(e, "state") for e in self.effects) or self._lib is None
        if per_step:
            outs = [self.step(dts[i], valves[i], pump[i], None if ex is None else ex[i]) for i in range(n_steps)]
            res = {k: np.array([getattr(o, k) for o in outs]) for k in
                   ("sensor_volts", "pressure", "angle", "supply_pressure", "supply_volts", "vcc")}
            res["time"] = t + dts
            return res
        out_p = np.zeros((n_steps, self.n))
        out_lag, out_th, out_ps = np.zeros_like(out_p), np.zeros_like(out_p), np.zeros(n_steps)
        self._lib.sg_replay(n_steps, self.n, dts, valves.ctypes.data, None if ex is None else ex.ctypes.data,
                            pump, self.GP, self.P, self.T, self.S, self.GS, out_p, out_lag, out_th, out_ps)
        return self._batch_output(t + dts, out_lag, out_p, out_th, out_ps)

    def sensor_transfer(self, plag, noise=0.0) -> np.ndarray:
        """Sensor outputs (V) of lagged pressures plag (Pa gauge; rows of n_ch) plus additive noise (V): vcc (offset +
        gain p) + noise, clipped to the sensors' output range (the replay's sensor model, vectorised).
        """
        sc = self.config.sensor
        vcc = sc.vcc * self._vcc_factor
        return np.clip(vcc * (self._sensor_offset + self._sensor_gain * plag) + noise, sc.v_min, vcc - sc.v_max_margin)

    # Vectorised sensor model and output effects for a replayed batch.
    def _batch_output(self, t, plag, p, theta, ps) -> dict:
        sc = self.config.sensor
        vcc = sc.vcc * self._vcc_factor
        volts = self.sensor_transfer(plag, self._rng.normal(0.0, 1.0, plag.shape) * self._sensor_noise)
        supply_volts = np.full(len(t), np.nan)
        if sc.supply_sensor:
            supply_volts = np.clip(vcc * (self._sensor_offset[0] + self._sensor_gain[0] * ps)
                                   + self._rng.normal(0.0, self._sensor_noise[0], len(t)),
                                   sc.v_min, vcc - sc.v_max_margin)
        res = {"time": t, "sensor_volts": volts, "pressure": p, "angle": theta, "supply_pressure": ps,
               "supply_volts": supply_volts, "vcc": np.full(len(t), vcc)}
        for f in self._faults + self.effects:
            if hasattr(f, "output"):
                for i in range(len(t)):
                    o = PlantOutput(volts[i], p[i], theta[i], supply_volts[i], ps[i], vcc, t[i])
                    o = f.output(self, o)
                    volts[i], supply_volts[i] = o.sensor_volts, o.supply_volts
        return res

    def inject_fault(self, name: str, channel=None, **params) -> None:
        """Injects a named fault (see softgrip.plant.faults); channel is 1-based, None = all channels."""
        self._faults.append(make_fault(name, channel, self.n, params))
        self.rebuild()

    def clear_faults(self) -> None:
        """Removes every injected fault."""
        self._faults = []
        self.rebuild()

    @property
    def faults(self) -> list:
        """A copy of the list of injected faults."""
        return list(self._faults)

    def add_effect(self, effect) -> None:
        """Adds an effect (an object with command, state, output or configure hooks) and rebuilds."""
        self.effects.append(effect)
        self.rebuild()

    def remove_effect(self, effect) -> None:
        """Removes an effect added by add_effect and rebuilds."""
        self.effects.remove(effect)
        self.rebuild()


# One flag per channel (bools, 0/1, an array of n) as a bit mask, bit c = channel c.
def replay_step_lengths(t) -> np.ndarray:
    """Step lengths (s) of replay rows at times t (s): row i is held until t[i+1], the last row for the median step
    (1 ms for a single row); C-contiguous.
    """
    t = np.asarray(t, dtype=float)
    return np.ascontiguousarray(np.diff(t, append=t[-1] + (np.median(np.diff(t)) if len(t) > 1 else 1e-3)))


def _bits(flags, n: int) -> int:
    return sum(1 << c for c, on in enumerate(np.asarray(flags, dtype=bool).reshape(n).tolist()) if on)


# Two ISO 6358 conductances in series: C = (C1^-2 + C2^-2)^-1/2 (the usual effective-area rule).
def _series(c1: float, c2: float) -> float:
    if c1 <= 0 or c2 <= 0:
        return 0.0
    return (c1 ** -2 + c2 ** -2) ** -0.5
