"""The one description of the plant kernel's flat arrays: per-channel parameters P (n_ch x NP), global
parameters GP, per-channel state S (n_ch x NS) and global state GS.

The Python names below (C_SUP = 0, ...) and the C header plant_layout.h, which kernel.c and the diagnosis's
truth kernel include, are both made from GROUPS. `python -m softgrip.plant.layout` rewrites the header;
`check_c_source` reports the enums of a C file that disagree with a group (a test runs both checks).
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

# group -> (its size constant, the index names in order, a one-line meaning per name)
GROUPS: dict[str, tuple[str, tuple[tuple[str, str], ...]]] = {
    "channel parameters (rows of P)": ("NP", (
        ("C_SUP", "sonic conductance supply -> chamber (valve and tube in series), m^3/(s Pa)"),
        ("B_SUP", "critical pressure ratio of that path"),
        ("C_VENT", "3/2 valve's own vent path chamber -> atmosphere (0 on 2/2 rigs)"),
        ("B_VENT", "critical ratio of the vent path"),
        ("C_EXH", "2/2 exhaust valve path chamber -> atmosphere"),
        ("B_EXH", "critical ratio of the exhaust path"),
        ("C_LEAK", "leak orifice to atmosphere"),
        ("B_LEAK", "critical ratio of the leak"),
        ("D_ON", "supply valve delay energised -> open, s"),
        ("D_OFF", "supply valve delay released -> closed, s"),
        ("DX_ON", "exhaust valve delay, command open -> open, s"),
        ("DX_OFF", "exhaust valve delay, command closed -> closed, s"),
        ("V0", "chamber volume at rest (airbags, dead volume, tube), m^3"),
        ("DV_DTH", "volume per bending angle, m^3/rad"),
        ("DV_DP", "wall compliance, m^3/Pa"),
        ("WN", "first bending mode, rad/s"),
        ("ZETA", "damping ratio"),
        ("STUCK_SUP", "supply valve forced: -1 free, 0 shut, 1 open"),
        ("STUCK_EXH", "exhaust valve forced: -1 free, 0 shut, 1 open"),
        ("TABLE_DP", "pressure step of the angle table, Pa"),
        ("K_CH", "barotropic index k of p ~ rho^k"),
        ("K_FAST", "fast polytropic index of the barotropic thermal relaxation"),
        ("HEAT", "thermal relaxation rate of the barotropic law, 1/s"),
        ("LAM_LEAK", "laminar leak, m^3 (ANR)/(s Pa gauge)"),
        ("LAW", "chamber law: 0 barotropic, 1 energy equation"),
        ("HA", "energy law: heat transfer to the walls, W/K"),
    )),
    "global parameters (GP)": ("NGP", (
        ("G_PATM", "atmospheric pressure, Pa"),
        ("G_K", "barotropic index of the supply node"),
        ("G_RHO_A", "air density at p_atm and the wall temperature, kg/m^3"),
        ("G_RHO_ANR", "ANR density, kg/m^3"),
        ("G_QFREE", "pump free flow, m^3/s ANR"),
        ("G_PMAX", "pump dead-head pressure, Pa gauge"),
        ("G_PUMP_SCALE", "pump flow factor (faults)"),
        ("G_VS", "supply node volume, m^3"),
        ("G_HMAX", "longest sub-step, s"),
        ("G_TAU", "sensor lag, s"),
        ("G_RLAM", "ISO 6358 laminar-zone start ratio"),
        ("G_CV", "specific heat at constant volume of air, J/(kg K)"),
        ("G_GAMMA", "ratio of specific heats of air"),
        ("G_SUP_KIND", "supply: 0 pump, 1 regulated"),
        ("G_SET", "regulated supply set pressure, Pa gauge"),
        ("G_FLOW_LIM", "regulator flow limit, kg/s (0 = unlimited)"),
        ("G_DROOP", "regulator droop, Pa per kg/s drawn"),
        ("G_REG_TAU", "regulator first-order response time, s"),
        ("G_SPIN_TAU", "pump spin-up time constant, s"),
    )),
    "channel state (rows of S)": ("NS", (
        ("S_M", "air mass in the chamber, kg"),
        ("S_TH", "bending angle, rad"),
        ("S_OM", "angular rate, rad/s"),
        ("S_VS_ACT", "supply valve actual position"),
        ("S_VS_CMD", "supply valve commanded position"),
        ("S_VS_T", "time since the supply command changed, s"),
        ("S_VE_ACT", "exhaust valve actual position"),
        ("S_VE_CMD", "exhaust valve commanded position"),
        ("S_VE_T", "time since the exhaust command changed, s"),
        ("S_PLAG", "sensor-lagged pressure, Pa gauge"),
        ("S_P", "chamber pressure, Pa gauge"),
        ("S_DP", "barotropic law: pressure above the static law while the air is off the wall temperature, Pa"),
        ("S_TR", "energy law: gas temperature / wall temperature"),
    )),
    "global state (GS)": ("NGS", (
        ("GS_MS", "air mass in the supply node, kg"),
        ("GS_IN", "cumulative mass delivered by the pump or regulator, kg"),
        ("GS_OUT", "cumulative mass vented to atmosphere, kg"),
        ("GS_T", "time, s"),
        ("GS_SPIN", "pump speed as a fraction of the commanded duty's full speed"),
        ("GS_PREG", "regulated supply pressure aimed at in the last sub-step, Pa gauge"),
        ("GS_QREG", "regulator flow delivered in the last sub-step, kg/s"),
    )),
}
TABLE_N = 64                     # points of each channel's quasi-static angle table

HEADER = Path(__file__).with_name("plant_layout.h")

for _size, _names in GROUPS.values():
    for _i, (_name, _doc) in enumerate(_names):
        globals()[_name] = _i
    globals()[_size] = len(_names)


def c_header() -> str:
    """The C header text generated from GROUPS (enums with the same names and values as this module)."""
    out = ["/* Generated by `python -m softgrip.plant.layout` from host/softgrip/plant/layout.py: do not edit. */",
           "#ifndef SOFTGRIP_PLANT_LAYOUT_H", "#define SOFTGRIP_PLANT_LAYOUT_H", ""]
    for title, (size, names) in GROUPS.items():
        out.append(f"/* {title} */")
        out.append("enum {")
        out += [f"    {name},  /* {doc} */" for name, doc in names]
        out.append(f"    {size}")
        out.append("};")
    out += [f"#define TABLE_N {TABLE_N}  /* points of each channel's quasi-static angle table */", "", "#endif", ""]
    return "\n".join(out)


def check_c_source(text: str, name: str = "source") -> list[str]:
    """Disagreements between the enums of C source text and GROUPS: an enum whose first name starts a group must list
    exactly that group's names (and its size constant last). Returns one line per disagreement.
    """
    text = re.sub(r"/\*.*?\*/|//[^\n]*", "", text, flags=re.S)
    firsts = {names[0][0]: (title, size, [n for n, _ in names]) for title, (size, names) in GROUPS.items()}
    problems = []
    for body in re.findall(r"enum\s*(?:\w+\s*)?\{([^}]*)\}", text):
        items = [x.split("=")[0].strip() for x in body.split(",") if x.strip()]
        if not items or items[0] not in firsts:
            continue
        title, size, want = firsts[items[0]]
        if items != want + [size]:
            missing = [n for n in want + [size] if n not in items]
            extra = [n for n in items if n not in want + [size]]
            problems.append(f"{name}: enum of {title} disagrees with softgrip.plant.layout"
                            + (f" (missing {', '.join(missing)})" if missing else "")
                            + (f" (not in the layout: {', '.join(extra)})" if extra else "")
                            + ("" if missing or extra else " (order)"))
    return problems


if __name__ == "__main__":
    HEADER.write_text(c_header())
    print(f"wrote {HEADER}", file=sys.stderr)
