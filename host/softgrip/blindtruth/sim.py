"""ctypes binding of the blind-truth kernel (kernel.c, layout in rig.h), compiled on first use by softgrip.cbuild."""
from __future__ import annotations

import ctypes as C
from pathlib import Path

import numpy as np

from .. import cbuild
from ..errors import SoftgripError

HERE = Path(__file__).parent
MAXCH = 4
NSEG = 4
NOUT = 9
NGOUT = 4

_CHAN_FIELDS = [
    ("pair22", C.c_int32), ("pad0", C.c_int32),
    ("area_sup", C.c_double), ("area_exh", C.c_double),
    ("on_dead", C.c_double), ("on_stroke", C.c_double), ("off_dead", C.c_double), ("off_stroke", C.c_double),
    ("xon_dead", C.c_double), ("xon_stroke", C.c_double), ("xoff_dead", C.c_double), ("xoff_stroke", C.c_double),
    ("stick_prob", C.c_double),
    ("tube_len", C.c_double), ("tube_d", C.c_double), ("tube_f", C.c_double),
    ("kink_theta", C.c_double), ("kink_factor", C.c_double),
    ("v0", C.c_double), ("gv", C.c_double), ("c_wall", C.c_double), ("bulge_p", C.c_double), ("bulge_c", C.c_double),
    ("ha", C.c_double), ("leak_a", C.c_double), ("leak_b", C.c_double),
    ("inertia", C.c_double), ("damping", C.c_double), ("k0", C.c_double), ("th_lim", C.c_double),
    ("prony_k", C.c_double * 2), ("prony_tau", C.c_double * 2),
    ("bw_k", C.c_double), ("bw_zmax", C.c_double), ("bw_n", C.c_double),
    ("mass", C.c_double), ("length", C.c_double), ("m_tip", C.c_double), ("phi0", C.c_double),
    ("bend_sign", C.c_double),
    ("sense_at_valve", C.c_int32), ("pad1", C.c_int32),
    ("s_zero", C.c_double), ("s_slope", C.c_double), ("s_noise", C.c_double), ("s_tau", C.c_double),
    ("s_tau2", C.c_double), ("drift_amp", C.c_double), ("drift_tau", C.c_double),
    ("emi_prob", C.c_double), ("emi_amp", C.c_double),
    ("set_zero", C.c_double), ("set_slope", C.c_double), ("cal_gain", C.c_double), ("cal_offset", C.c_double),
    ("kp", C.c_double), ("ki", C.c_double), ("kd", C.c_double), ("kff", C.c_double),
    ("rate_limit", C.c_double), ("p_max", C.c_double),
    ("filter_alpha", C.c_double), ("min_pulse_ticks", C.c_double), ("phase", C.c_double),
]


class Chan(C.Structure):
    """The per-channel parameter struct of the blind-truth kernel (rig.h), SI units."""
    _fields_ = _CHAN_FIELDS


class Rig(C.Structure):
    """The rig parameter struct of the blind-truth kernel (rig.h), SI units."""
    _fields_ = [
        ("nch", C.c_int32), ("n_ticks", C.c_int32), ("n_sub", C.c_int32), ("supply_kind", C.c_int32),
        ("supply_fitted", C.c_int32), ("exhaust_valves", C.c_int32), ("period_ticks", C.c_int32), ("pad", C.c_int32),
        ("p_atm", C.c_double), ("temp", C.c_double),
        ("v_tank", C.c_double), ("v_man", C.c_double), ("man_a", C.c_double), ("man_b", C.c_double),
        ("disp", C.c_double), ("eps", C.c_double), ("n_poly", C.c_double), ("load_frac", C.c_double),
        ("motor_r", C.c_double), ("motor_k", C.c_double), ("motor_j", C.c_double), ("motor_b", C.c_double),
        ("motor_tc", C.c_double),
        ("v_batt", C.c_double), ("r_batt", C.c_double), ("batt_drain", C.c_double), ("batt_min", C.c_double),
        ("pump_duty", C.c_double), ("pump_idle", C.c_double), ("supply_on", C.c_double), ("supply_off", C.c_double),
        ("sup_zero", C.c_double), ("sup_slope", C.c_double), ("sup_set_zero", C.c_double),
        ("sup_set_slope", C.c_double), ("sup_noise", C.c_double),
        ("p_line", C.c_double), ("p_set", C.c_double), ("reg_area", C.c_double), ("reg_exh_area", C.c_double),
        ("reg_kx", C.c_double), ("reg_tau", C.c_double), ("reg_tau_valve", C.c_double),
        ("t0", C.c_double), ("seed", C.c_uint64),
        ("ch", Chan * MAXCH),
    ]


_lib = None


def _load():
    global _lib
    if _lib is None:
        so = cbuild.build_shared("blindtruth", HERE / "kernel.c", headers=(HERE / "rig.h",), include_dirs=(HERE,))
        if so is None:
            raise SoftgripError("the blind truth needs a C compiler (cc or gcc) on the PATH")
        lib = C.CDLL(str(so))
        lib.bt_run.argtypes = [C.POINTER(Rig), C.POINTER(C.c_int32), C.POINTER(C.c_double),
                               C.POINTER(C.c_double), C.POINTER(C.c_double)]
        lib.bt_run.restype = C.c_int
        if lib.bt_sizeof_rig() != C.sizeof(Rig):
            raise SoftgripError("blindtruth: rig.h and sim.py disagree on the rig layout")
        _lib = lib
    return _lib


def fill(struct, values: dict):
    """Copies a dict of field values into a ctypes struct (unknown names raise KeyError)."""
    names = {f[0] for f in struct._fields_}
    for k, v in values.items():
        if k not in names:
            raise KeyError(f"{type(struct).__name__} has no field {k}")
        cur = getattr(struct, k)
        if isinstance(cur, C.Array):
            for i, x in enumerate(v):
                cur[i] = float(x)
        elif isinstance(cur, int):
            setattr(struct, k, int(v))
        else:
            setattr(struct, k, float(v))


def run(glob: dict, chans: list[dict], cmd_mode: np.ndarray, cmd_val: np.ndarray):
    """Runs the kernel; cmd_mode/cmd_val are (ticks, channels). Returns (per-channel out, global out)."""
    lib = _load()
    rig = Rig()
    fill(rig, glob)
    nch = len(chans)
    rig.nch = nch
    rig.n_ticks = cmd_mode.shape[0]
    for i, ch in enumerate(chans):
        fill(rig.ch[i], ch)
    mode = np.ascontiguousarray(cmd_mode, dtype=np.int32)
    val = np.ascontiguousarray(cmd_val, dtype=np.float64)
    out = np.zeros((rig.n_ticks, nch, NOUT))
    gout = np.zeros((rig.n_ticks, NGOUT))
    lib.bt_run(C.byref(rig), mode.ctypes.data_as(C.POINTER(C.c_int32)), val.ctypes.data_as(C.POINTER(C.c_double)),
               out.ctypes.data_as(C.POINTER(C.c_double)), gout.ctypes.data_as(C.POINTER(C.c_double)))
    return out, gout
