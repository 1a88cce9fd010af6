"""Pure-Python reference of the time-stepping kernel (kernel.c does the same arithmetic, faster).

Used when no C compiler is available and by the test that checks the C kernel against it."""
from __future__ import annotations

import math

from .layout import (B_EXH, B_LEAK, B_SUP, B_VENT, C_EXH, C_LEAK, C_SUP, C_VENT, D_OFF, D_ON, DV_DP, DV_DTH,
                     DX_OFF, DX_ON, G_HMAX, HEAT, K_CH, K_FAST, LAM_LEAK, S_DP, G_K, G_PATM, G_PMAX, G_PUMP_SCALE, G_QFREE, G_RHO_A, G_RHO_ANR,
                     G_RLAM, G_TAU, G_VS, GS_IN, GS_MS, GS_OUT, GS_T, S_M, S_OM, S_P, S_PLAG, S_TH, S_VE_ACT,
                     S_VE_CMD, S_VE_T, S_VS_ACT, S_VS_CMD, S_VS_T, STUCK_EXH, STUCK_SUP, TABLE_DP, TABLE_N, V0,
                     WN, ZETA)


# ISO 6358 mass flow (kg/s) from absolute pressure pu to pd, signed, with a linear laminar end zone.
def iso_flow(c, b, pu, pd, rho_anr, r_lam):
    if c <= 0.0:
        return 0.0
    sign = 1.0
    if pd > pu:
        pu, pd, sign = pd, pu, -1.0
    if pu <= 0.0:
        return 0.0
    r = pd / pu
    if r <= b:
        phi = 1.0
    elif r < r_lam:
        q = (r - b) / (1.0 - b)
        phi = math.sqrt(1.0 - q * q)
    else:
        q = (r_lam - b) / (1.0 - b)
        phi = math.sqrt(1.0 - q * q) * (1.0 - r) / (1.0 - r_lam)
    return sign * c * pu * rho_anr * phi


# Quasi-static angle (rad) at gauge pressure pg from the odd-symmetric table.
def table_angle(tab, dp, pg):
    s = -1.0 if pg < 0.0 else 1.0
    x = abs(pg) / dp
    i = min(int(x), TABLE_N - 2)
    return s * (tab[i] + (tab[i + 1] - tab[i]) * (x - i))


def _pressure_abs(m, v, gp):
    return gp[G_PATM] * (m / (v * gp[G_RHO_A])) ** gp[G_K]


# Chamber absolute pressure: the static polytropic law p ~ rho^k plus the thermal deviation S_DP.
def _chamber_p(m, v, p, s, gp):
    return gp[G_PATM] * (m / (v * gp[G_RHO_A])) ** p[K_CH] + s[S_DP]


def _is_open(s, p, supply):
    stuck = p[STUCK_SUP] if supply else p[STUCK_EXH]
    if stuck >= 0.0:
        return stuck > 0.5
    return (s[S_VS_ACT] if supply else s[S_VE_ACT]) > 0.5


def _volume(p, s):
    return _volume_at(p, s, s[S_P])


def _volume_at(p, s, pg):
    return max(p[V0] + p[DV_DTH] * s[S_TH] + p[DV_DP] * pg, 0.5 * p[V0])


# Integrates all channels over a segment of length t with constant valve positions (lists of lists).
def _integrate(n, t, pump, gp, P, T, S, GS):
    steps = max(1, math.ceil(t / gp[G_HMAX] - 1e-9))
    h = t / steps
    alpha = 1.0 - math.exp(-h / gp[G_TAU])
    for _ in range(steps):
        ps = _pressure_abs(GS[GS_MS], gp[G_VS], gp)
        back = min((ps - gp[G_PATM]) / gp[G_PMAX], 1.0)
        q = max(gp[G_RHO_ANR] * gp[G_QFREE] * gp[G_PUMP_SCALE] * pump * (1.0 - back), 0.0)
        to_valves = vented = 0.0
        for c in range(n):
            p, s = P[c], S[c]
            v, m0 = _volume(p, s), s[S_M]
            pc = _chamber_p(s[S_M], v, p, s, gp)
            pg = pc - gp[G_PATM]
            fin = fout = 0.0
            if _is_open(s, p, True):
                fin = iso_flow(p[C_SUP], p[B_SUP], ps, pc, gp[G_RHO_ANR], gp[G_RLAM])
            else:
                fout += iso_flow(p[C_VENT], p[B_VENT], pc, gp[G_PATM], gp[G_RHO_ANR], gp[G_RLAM])
            if _is_open(s, p, False):
                fout += iso_flow(p[C_EXH], p[B_EXH], pc, gp[G_PATM], gp[G_RHO_ANR], gp[G_RLAM])
            fout += iso_flow(p[C_LEAK], p[B_LEAK], pc, gp[G_PATM], gp[G_RHO_ANR], gp[G_RLAM])
            fout += p[LAM_LEAK] * gp[G_RHO_ANR] * pg
            thq = table_angle(T[c], p[TABLE_DP], pg)
            s[S_OM] += h * (p[WN] * p[WN] * (thq - s[S_TH]) - 2.0 * p[ZETA] * p[WN] * s[S_OM])
            s[S_TH] += h * s[S_OM]
            s[S_PLAG] += (pg - s[S_PLAG]) * alpha
            s[S_P] = pg
            s[S_M] = max(s[S_M] + h * (fin - fout), 1e-15)
            if p[K_FAST] != p[K_CH] or s[S_DP] != 0.0:
                # a change of density moves the pressure along the fast index; the difference to the static
                # law relaxes at HEAT (the air's temperature returning to the walls')
                r0 = m0 / (v * gp[G_RHO_A])
                r1 = s[S_M] / (_volume_at(p, s, pg) * gp[G_RHO_A])
                s[S_DP] += gp[G_PATM] * (r1 ** p[K_FAST] - r0 ** p[K_FAST] - r1 ** p[K_CH] + r0 ** p[K_CH])
                s[S_DP] -= h * p[HEAT] * s[S_DP]
            to_valves += fin
            vented += fout
        GS[GS_MS] = max(GS[GS_MS] + h * (q - to_valves), 1e-15)
        GS[GS_IN] += h * q
        GS[GS_OUT] += h * vented
    for c in range(n):
        S[c][S_P] = _chamber_p(S[c][S_M], _volume(P[c], S[c]), P[c], S[c], gp) - gp[G_PATM]
    GS[GS_T] += t


# One plant step of length dt with commands held constant; valve delays split the step.
def step(n, dt, valves, exhaust, pump, gp, P, T, S, GS):
    for c in range(n):
        s = S[c]
        vs = 1.0 if valves[c] else 0.0
        ve = (1.0 if exhaust[c] else 0.0) if exhaust is not None else 0.0
        if vs != s[S_VS_CMD]:
            s[S_VS_CMD], s[S_VS_T] = vs, 0.0
        if ve != s[S_VE_CMD]:
            s[S_VE_CMD], s[S_VE_T] = ve, 0.0
    remaining = dt
    while remaining > 0.0:
        seg = remaining
        for c in range(n):
            p, s = P[c], S[c]
            if s[S_VS_ACT] != s[S_VS_CMD]:
                seg = min(seg, max((p[D_ON] if s[S_VS_CMD] > 0.5 else p[D_OFF]) - s[S_VS_T], 0.0))
            if s[S_VE_ACT] != s[S_VE_CMD]:
                seg = min(seg, max((p[DX_ON] if s[S_VE_CMD] > 0.5 else p[DX_OFF]) - s[S_VE_T], 0.0))
        if seg > 0.0:
            _integrate(n, seg, pump, gp, P, T, S, GS)
        for c in range(n):
            p, s = P[c], S[c]
            s[S_VS_T] += seg
            s[S_VE_T] += seg
            if s[S_VS_ACT] != s[S_VS_CMD] and s[S_VS_T] >= (p[D_ON] if s[S_VS_CMD] > 0.5 else p[D_OFF]) - 1e-12:
                s[S_VS_ACT] = s[S_VS_CMD]
            if s[S_VE_ACT] != s[S_VE_CMD] and s[S_VE_T] >= (p[DX_ON] if s[S_VE_CMD] > 0.5 else p[DX_OFF]) - 1e-12:
                s[S_VE_ACT] = s[S_VE_CMD]
        remaining -= seg
        if remaining < 1e-15:
            break
