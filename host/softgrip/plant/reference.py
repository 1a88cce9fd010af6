"""Pure-Python reference of the time-stepping kernel (kernel.c does the same arithmetic, faster).

Used when no C compiler is available and by the test that checks the C kernel against it."""
from __future__ import annotations

import math

from .layout import (B_EXH, B_LEAK, B_SUP, B_VENT, C_EXH, C_LEAK, C_SUP, C_VENT, D_OFF, D_ON, DV_DP, DV_DTH,
                     DX_OFF, DX_ON, G_CV, G_DROOP, G_FLOW_LIM, G_GAMMA, G_HMAX, G_K, G_PATM, G_PMAX, G_PUMP_SCALE,
                     G_QFREE, G_REG_TAU, G_RHO_A, G_RHO_ANR, G_RLAM, G_SET, G_SPIN_TAU, G_SUP_KIND, G_TAU, G_VS,
                     GS_IN, GS_MS, GS_OUT, GS_PREG, GS_QREG, GS_SPIN, GS_T, HA, HEAT, K_CH, K_FAST, LAM_LEAK, LAW,
                     S_DP, S_M, S_OM, S_P, S_PLAG, S_TH, S_TR, S_VE_ACT, S_VE_CMD, S_VE_T, S_VS_ACT, S_VS_CMD,
                     S_VS_T, STUCK_EXH, STUCK_SUP, TABLE_DP, TABLE_N, V0, WN, ZETA)


def iso_flow(c, b, pu, pd, rho_anr, r_lam):
    """ISO 6358 mass flow (kg/s) from absolute pressure pu (Pa) to pd (Pa), signed, with a linear laminar end zone; c in
    m^3/(s Pa), rho_anr in kg/m^3.
    """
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


def table_angle(tab, dp, pg):
    """Quasi-static angle (rad) at gauge pressure pg (Pa) from the odd-symmetric table with pressure step dp (Pa)."""
    s = -1.0 if pg < 0.0 else 1.0
    x = abs(pg) / dp
    i = min(int(x), TABLE_N - 2)
    return s * (tab[i] + (tab[i + 1] - tab[i]) * (x - i))


def _pressure_abs(m, v, gp):
    return gp[G_PATM] * (m / (v * gp[G_RHO_A])) ** gp[G_K]


# Chamber absolute pressure: the static polytropic law p ~ rho^k plus the thermal deviation S_DP, or with the
# energy law the ideal gas p = rho R T (S_TR = T / T_wall).
def _chamber_p(m, v, p, s, gp):
    if p[LAW] > 0.5:
        return gp[G_PATM] * m / (v * gp[G_RHO_A]) * s[S_TR]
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


# Energy law over one sub-step: the gas temperature from the energy balance (inflow enthalpy at the wall
# temperature, outflow at the gas's, p dV work), then its exact relaxation to the walls through HA.
def _energy_update(p, s, gp, m0, v0, v1, pc, h, fin, fout):
    cv = gp[G_CV]
    cp = cv * gp[G_GAMMA]
    tw = gp[G_PATM] / (gp[G_RHO_A] * (cp - cv))
    tr = s[S_TR]
    h_in = fin if fin > 0.0 else fin * tr
    u = m0 * cv * tr * tw + h * cp * tw * (h_in - fout * tr) - pc * (v1 - v0)
    tr = max(u / (s[S_M] * cv * tw), 0.05)
    s[S_TR] = 1.0 + (tr - 1.0) * math.exp(-h * p[HA] / (s[S_M] * cv))


# Regulated supply over one sub-step: the flow (kg/s, within the flow limit) that moves the supply node toward
# the regulator's static characteristic, set pressure - droop x the flow the valves draw (to_valves), with the
# time constant response_time + droop x the node's capacitance (with no response time: a source behind the droop
# resistance; with neither: the node held at the set pressure).
def _regulator_flow(h, to_valves, gp, GS):
    ps = _pressure_abs(GS[GS_MS], gp[G_VS], gp)
    cap = GS[GS_MS] / (gp[G_K] * ps)
    target = max(gp[G_SET] - gp[G_DROOP] * max(to_valves, 0.0), 0.0)    # a regulator does not pull a vacuum
    tc = gp[G_REG_TAU] + gp[G_DROOP] * cap
    if tc > 0.0:
        target += (ps - gp[G_PATM] - target) * math.exp(-h / tc)
    m_new = gp[G_RHO_A] * gp[G_VS] * ((target + gp[G_PATM]) / gp[G_PATM]) ** (1.0 / gp[G_K])
    q = (m_new - GS[GS_MS]) / h + to_valves
    if gp[G_FLOW_LIM] > 0.0:
        q = min(max(q, -gp[G_FLOW_LIM]), gp[G_FLOW_LIM])
    GS[GS_PREG] = target
    GS[GS_QREG] = q
    return q


# Integrates all channels over a segment of length t with constant valve positions (lists of lists).
def _integrate(n, t, pump, gp, P, T, S, GS):
    steps = max(1, math.ceil(t / gp[G_HMAX] - 1e-9))
    h = t / steps
    alpha = 1.0 - math.exp(-h / gp[G_TAU])
    spin_a = 1.0 - math.exp(-h / gp[G_SPIN_TAU]) if gp[G_SPIN_TAU] > 0.0 else 1.0
    for _ in range(steps):
        ps = _pressure_abs(GS[GS_MS], gp[G_VS], gp)
        to_valves = vented = 0.0
        for c in range(n):
            p, s = P[c], S[c]
            v, m0 = _volume(p, s), s[S_M]
            pc = _chamber_p(s[S_M], v, p, s, gp)
            pg = pc - gp[G_PATM]
            out_t = 1.0 / math.sqrt(s[S_TR]) if p[LAW] > 0.5 else 1.0   # orifice mass flow ~ p_up / sqrt(T_up)
            fin = fout = 0.0
            if _is_open(s, p, True):
                fin = iso_flow(p[C_SUP], p[B_SUP], ps, pc, gp[G_RHO_ANR], gp[G_RLAM])
                if fin < 0.0:
                    fin *= out_t
            else:
                fout += out_t * iso_flow(p[C_VENT], p[B_VENT], pc, gp[G_PATM], gp[G_RHO_ANR], gp[G_RLAM])
            if _is_open(s, p, False):
                fout += out_t * iso_flow(p[C_EXH], p[B_EXH], pc, gp[G_PATM], gp[G_RHO_ANR], gp[G_RLAM])
            fout += out_t * iso_flow(p[C_LEAK], p[B_LEAK], pc, gp[G_PATM], gp[G_RHO_ANR], gp[G_RLAM])
            fout += p[LAM_LEAK] * gp[G_RHO_ANR] * pg
            thq = table_angle(T[c], p[TABLE_DP], pg)
            s[S_OM] += h * (p[WN] * p[WN] * (thq - s[S_TH]) - 2.0 * p[ZETA] * p[WN] * s[S_OM])
            s[S_TH] += h * s[S_OM]
            s[S_PLAG] += (pg - s[S_PLAG]) * alpha
            s[S_P] = pg
            s[S_M] = max(s[S_M] + h * (fin - fout), 1e-15)
            if p[LAW] > 0.5:
                _energy_update(p, s, gp, m0, v, _volume_at(p, s, pg), pc, h, fin, fout)
            elif p[K_FAST] != p[K_CH] or s[S_DP] != 0.0:
                # a change of density moves the pressure along the fast index; the difference to the static
                # law relaxes at HEAT (the air's temperature returning to the walls')
                r0 = m0 / (v * gp[G_RHO_A])
                r1 = s[S_M] / (_volume_at(p, s, pg) * gp[G_RHO_A])
                s[S_DP] += gp[G_PATM] * (r1 ** p[K_FAST] - r0 ** p[K_FAST] - r1 ** p[K_CH] + r0 ** p[K_CH])
                s[S_DP] -= h * p[HEAT] * s[S_DP]
            to_valves += fin
            vented += fout
        if gp[G_SUP_KIND] > 0.5:
            q = _regulator_flow(h, to_valves, gp, GS)
        else:
            GS[GS_SPIN] += (pump - GS[GS_SPIN]) * spin_a
            back = min((ps - gp[G_PATM]) / gp[G_PMAX], 1.0)
            q = max(gp[G_RHO_ANR] * gp[G_QFREE] * gp[G_PUMP_SCALE] * GS[GS_SPIN] * (1.0 - back), 0.0)
        GS[GS_MS] = max(GS[GS_MS] + h * (q - to_valves), 1e-15)
        GS[GS_IN] += h * q
        GS[GS_OUT] += h * vented
    for c in range(n):
        S[c][S_P] = _chamber_p(S[c][S_M], _volume(P[c], S[c]), P[c], S[c], gp) - gp[G_PATM]
    GS[GS_T] += t


def step(n, dt, valves, exhaust, pump, gp, P, T, S, GS):
    """One plant step of length dt (s) with commands held constant (pump duty 0..1); valve delays split the step."""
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
