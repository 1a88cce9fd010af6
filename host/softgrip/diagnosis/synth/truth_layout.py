"""Index layout of the truth kernel's parameter arrays (keep in step with truth_kernel.c)."""

TP_NAMES = ("dv", "gain", "lag1", "lag2", "coil_tau", "coil_on", "coil_off", "csup_f", "bsup", "cexh_f",
            "tube_n", "tube_vol", "tube_c", "valve_c", "valve_ce", "leak_k", "therm_tau",
            "cg1", "cg2", "cg3", "ct1", "ct2", "ct3", "hyst_z", "payload_a", "drift_k", "drift_tau",
            "xtalk", "crack", "phase", "tube_vt", "payload_m")
TP = {name: i for i, name in enumerate(TP_NAMES)}
NTP = len(TP_NAMES)
# Neutral (no-effect) value of each per-channel truth parameter.
TP_NEUTRAL = {"gain": 1.0, "csup_f": 1.0, "cexh_f": 1.0, "bsup": -1.0, "ct1": 1.0, "ct2": 1.0, "ct3": 1.0,
              "drift_tau": 1.0}

TG_NAMES = ("sag_pump", "sag_coil", "sag_tau", "pump_f", "pump_alpha", "pump_pmax_f", "vref", "h",
            "zero", "slope", "t0")
TG = {name: i for i, name in enumerate(TG_NAMES)}
NTG = len(TG_NAMES)
TG_NEUTRAL = {"pump_f": 1.0, "pump_alpha": 1.0, "pump_pmax_f": 1.0, "vref": 5.0}
