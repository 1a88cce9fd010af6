/* softgrip plant time-stepping kernel: pneumatics + finger dynamics per channel, explicit sub-steps.
 * Mirror of host/softgrip/plant/reference.py (the reference implementation a test compares against);
 * array layout: plant_layout.h, generated from host/softgrip/plant/layout.py. Compiled on first use, loaded with
 * ctypes. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "pneumatics.h"

#define MAX_CH 8

static double pressure_abs(double m, double v, const double *gp) {
    return gp[G_PATM] * pow(m / (v * gp[G_RHO_A]), gp[G_K]);
}

/* Chamber absolute pressure: the static polytropic law p ~ rho^k plus the thermal deviation S_DP, or with the
 * energy law the ideal gas p = rho R T (S_TR = T / T_wall). */
static double chamber_p(double m, double v, const double *p, const double *s, const double *gp) {
    if (p[LAW] > 0.5) return gp[G_PATM] * m / (v * gp[G_RHO_A]) * s[S_TR];
    return gp[G_PATM] * pow(m / (v * gp[G_RHO_A]), p[K_CH]) + s[S_DP];
}

/* Chamber volume from the bending angle and the wall's pressure compliance. */
static double chamber_v(const double *p, const double *s, double pg) {
    double v = p[V0] + p[DV_DTH] * s[S_TH] + p[DV_DP] * pg;
    return v < 0.5 * p[V0] ? 0.5 * p[V0] : v;
}

static int is_open(const double *s, const double *p, int supply) {
    double stuck = supply ? p[STUCK_SUP] : p[STUCK_EXH];
    if (stuck >= 0.0) return stuck > 0.5;
    return (supply ? s[S_VS_ACT] : s[S_VE_ACT]) > 0.5;
}

/* Energy law over one sub-step: the gas temperature from the energy balance (inflow enthalpy at the wall
 * temperature, outflow at the gas's, p dV work), then its exact relaxation to the walls through HA. */
static void energy_update(const double *p, double *s, const double *gp, double m0, double v0, double v1,
                          double pc, double h, double fin, double fout) {
    double cv = gp[G_CV], cp = cv * gp[G_GAMMA], tw = gp[G_PATM] / (gp[G_RHO_A] * (cp - cv)), tr = s[S_TR];
    double h_in = fin > 0.0 ? fin : fin * tr, u;
    u = m0 * cv * tr * tw + h * cp * tw * (h_in - fout * tr) - pc * (v1 - v0);
    tr = u / (s[S_M] * cv * tw);
    if (tr < 0.05) tr = 0.05;
    s[S_TR] = 1.0 + (tr - 1.0) * exp(-h * p[HA] / (s[S_M] * cv));
}

/* Regulated supply over one sub-step: the flow (kg/s, within the flow limit) that moves the supply node toward
 * the regulator's static characteristic, set pressure - droop x the flow the valves draw (to_valves), with the
 * time constant response_time + droop x the node's capacitance (with no response time: a source behind the droop
 * resistance; with neither: the node held at the set pressure). */
static double regulator_flow(double h, double to_valves, const double *gp, double *GS) {
    double ps = pressure_abs(GS[GS_MS], gp[G_VS], gp), cap = GS[GS_MS] / (gp[G_K] * ps), tc, target, m_new, q;
    target = gp[G_SET] - gp[G_DROOP] * (to_valves > 0.0 ? to_valves : 0.0);
    if (target < 0.0) target = 0.0;   /* a regulator does not pull a vacuum */
    tc = gp[G_REG_TAU] + gp[G_DROOP] * cap;
    if (tc > 0.0) target += (ps - gp[G_PATM] - target) * exp(-h / tc);
    m_new = gp[G_RHO_A] * gp[G_VS] * pow((target + gp[G_PATM]) / gp[G_PATM], 1.0 / gp[G_K]);
    q = (m_new - GS[GS_MS]) / h + to_valves;
    if (gp[G_FLOW_LIM] > 0.0) {
        if (q > gp[G_FLOW_LIM]) q = gp[G_FLOW_LIM];
        if (q < -gp[G_FLOW_LIM]) q = -gp[G_FLOW_LIM];
    }
    GS[GS_PREG] = target;
    GS[GS_QREG] = q;
    return q;
}

/* Integrates all channels over a segment of length t with constant valve positions. */
static void integrate(int n, double t, double pump, const double *gp, const double *P, const double *T,
                      double *S, double *GS) {
    int steps = (int)ceil(t / gp[G_HMAX] - 1e-9), k, c;
    double h, alpha, spin_a;
    if (steps < 1) steps = 1;
    h = t / steps;
    alpha = 1.0 - exp(-h / gp[G_TAU]);
    spin_a = gp[G_SPIN_TAU] > 0.0 ? 1.0 - exp(-h / gp[G_SPIN_TAU]) : 1.0;
    for (k = 0; k < steps; k++) {
        double ps = pressure_abs(GS[GS_MS], gp[G_VS], gp), to_valves = 0.0, vented = 0.0, q = 0.0, back;
        for (c = 0; c < n; c++) {
            const double *p = P + c * NP;
            double *s = S + c * NS;
            double v = chamber_v(p, s, s[S_P]), pc, pg, fin = 0.0, fout = 0.0, thq, m0 = s[S_M], out_t = 1.0;
            pc = chamber_p(s[S_M], v, p, s, gp);
            pg = pc - gp[G_PATM];
            if (p[LAW] > 0.5) out_t = 1.0 / sqrt(s[S_TR]);   /* orifice mass flow ~ p_up / sqrt(T_up) */
            if (is_open(s, p, 1)) {
                fin = iso_flow(p[C_SUP], p[B_SUP], ps, pc, gp[G_RHO_ANR], gp[G_RLAM]);
                if (fin < 0.0) fin *= out_t;
            } else fout += out_t * iso_flow(p[C_VENT], p[B_VENT], pc, gp[G_PATM], gp[G_RHO_ANR], gp[G_RLAM]);
            if (is_open(s, p, 0))
                fout += out_t * iso_flow(p[C_EXH], p[B_EXH], pc, gp[G_PATM], gp[G_RHO_ANR], gp[G_RLAM]);
            fout += out_t * iso_flow(p[C_LEAK], p[B_LEAK], pc, gp[G_PATM], gp[G_RHO_ANR], gp[G_RLAM]);
            fout += p[LAM_LEAK] * gp[G_RHO_ANR] * pg;
            thq = table_angle(T + c * TABLE_N, p[TABLE_DP], pg);
            s[S_OM] += h * (p[WN] * p[WN] * (thq - s[S_TH]) - 2.0 * p[ZETA] * p[WN] * s[S_OM]);
            s[S_TH] += h * s[S_OM];
            s[S_PLAG] += (pg - s[S_PLAG]) * alpha;
            s[S_P] = pg;
            s[S_M] += h * (fin - fout);
            if (s[S_M] < 1e-15) s[S_M] = 1e-15;
            if (p[LAW] > 0.5) {
                energy_update(p, s, gp, m0, v, chamber_v(p, s, pg), pc, h, fin, fout);
            } else if (p[K_FAST] != p[K_CH] || s[S_DP] != 0.0) {
                /* a change of density moves the pressure along the fast index; the difference to the static
                 * law relaxes at HEAT (the air's temperature returning to the walls') */
                double r0 = m0 / (v * gp[G_RHO_A]), r1 = s[S_M] / (chamber_v(p, s, pg) * gp[G_RHO_A]);
                s[S_DP] += gp[G_PATM] * (pow(r1, p[K_FAST]) - pow(r0, p[K_FAST]) - pow(r1, p[K_CH]) + pow(r0, p[K_CH]));
                s[S_DP] -= h * p[HEAT] * s[S_DP];
            }
            to_valves += fin;
            vented += fout;
        }
        if (gp[G_SUP_KIND] > 0.5) {
            q = regulator_flow(h, to_valves, gp, GS);
        } else {
            GS[GS_SPIN] += (pump - GS[GS_SPIN]) * spin_a;
            back = (ps - gp[G_PATM]) / gp[G_PMAX];
            if (back > 1.0) back = 1.0;
            q = gp[G_RHO_ANR] * gp[G_QFREE] * gp[G_PUMP_SCALE] * GS[GS_SPIN] * (1.0 - back);
            if (q < 0.0) q = 0.0;
        }
        GS[GS_MS] += h * (q - to_valves);
        if (GS[GS_MS] < 1e-15) GS[GS_MS] = 1e-15;
        GS[GS_IN] += h * q;
        GS[GS_OUT] += h * vented;
    }
    for (c = 0; c < n; c++) {
        const double *p = P + c * NP;
        double *s = S + c * NS;
        s[S_P] = chamber_p(s[S_M], chamber_v(p, s, s[S_P]), p, s, gp) - gp[G_PATM];
    }
    GS[GS_T] += t;
}

/* One plant step of length dt with commands held constant; valve delays split the step. */
void sg_step(int n, double dt, const uint8_t *valves, const uint8_t *exhaust, double pump, const double *gp,
             const double *P, const double *T, double *S, double *GS) {
    double remaining = dt;
    int c;
    for (c = 0; c < n; c++) {
        double *s = S + c * NS;
        double vs = valves[c] ? 1.0 : 0.0, ve = exhaust ? (exhaust[c] ? 1.0 : 0.0) : 0.0;
        if (vs != s[S_VS_CMD]) { s[S_VS_CMD] = vs; s[S_VS_T] = 0.0; }
        if (ve != s[S_VE_CMD]) { s[S_VE_CMD] = ve; s[S_VE_T] = 0.0; }
    }
    while (remaining > 0.0) {
        double seg = remaining;
        for (c = 0; c < n; c++) {
            const double *p = P + c * NP;
            double *s = S + c * NS, left;
            if (s[S_VS_ACT] != s[S_VS_CMD]) {
                left = (s[S_VS_CMD] > 0.5 ? p[D_ON] : p[D_OFF]) - s[S_VS_T];
                if (left < 0.0) left = 0.0;
                if (left < seg) seg = left;
            }
            if (s[S_VE_ACT] != s[S_VE_CMD]) {
                left = (s[S_VE_CMD] > 0.5 ? p[DX_ON] : p[DX_OFF]) - s[S_VE_T];
                if (left < 0.0) left = 0.0;
                if (left < seg) seg = left;
            }
        }
        if (seg > 0.0) integrate(n, seg, pump, gp, P, T, S, GS);
        for (c = 0; c < n; c++) {
            const double *p = P + c * NP;
            double *s = S + c * NS;
            s[S_VS_T] += seg;
            s[S_VE_T] += seg;
            if (s[S_VS_ACT] != s[S_VS_CMD] && s[S_VS_T] >= (s[S_VS_CMD] > 0.5 ? p[D_ON] : p[D_OFF]) - 1e-12)
                s[S_VS_ACT] = s[S_VS_CMD];
            if (s[S_VE_ACT] != s[S_VE_CMD] && s[S_VE_T] >= (s[S_VE_CMD] > 0.5 ? p[DX_ON] : p[DX_OFF]) - 1e-12)
                s[S_VE_ACT] = s[S_VE_CMD];
        }
        remaining -= seg;
        if (remaining < 1e-15) break;
    }
}

/* Batch replay: n_steps steps; records chamber pressure, lagged pressure, angle and supply pressure. */
void sg_replay(int n_steps, int n, const double *dts, const uint8_t *valves, const uint8_t *exhaust,
               const double *pump, const double *gp, const double *P, const double *T, double *S, double *GS,
               double *out_p, double *out_plag, double *out_th, double *out_ps) {
    int i, c;
    for (i = 0; i < n_steps; i++) {
        sg_step(n, dts[i], valves + (size_t)i * n, exhaust ? exhaust + (size_t)i * n : 0, pump[i], gp, P, T, S, GS);
        for (c = 0; c < n; c++) {
            out_p[(size_t)i * n + c] = S[c * NS + S_P];
            out_plag[(size_t)i * n + c] = S[c * NS + S_PLAG];
            out_th[(size_t)i * n + c] = S[c * NS + S_TH];
        }
        out_ps[i] = pressure_abs(GS[GS_MS], gp[G_VS], gp) - gp[G_PATM];
    }
}

/* sg_step with the commands as bit masks (bit c = channel c; exhaust_bits < 0: no exhaust command), so a caller
 * passes plain integers instead of building arrays for every step. */
void sg_step_bits(int n, double dt, unsigned valve_bits, int exhaust_bits, double pump, const double *gp,
                  const double *P, const double *T, double *S, double *GS) {
    uint8_t v[MAX_CH], x[MAX_CH];
    int c;
    for (c = 0; c < n && c < MAX_CH; c++) {
        v[c] = (uint8_t)(valve_bits >> c & 1u);
        x[c] = (uint8_t)(exhaust_bits >= 0 && ((unsigned)exhaust_bits >> c & 1u));
    }
    sg_step(n, dt, v, exhaust_bits >= 0 ? x : 0, pump, gp, P, T, S, GS);
}

/* The sensors after a step, into out (3n + 2): sensor volts [0, n) from the lagged pressures, vcc (offset + gain p)
 * + noise z, clipped to v_min..v_max; chamber pressures [n, 2n); angles [2n, 3n); supply pressure; supply sensor
 * volts (the same transfer as channel 1's sensor with noise z[n]) when `supply` is nonzero, else NaN.
 * sens: offset[n], gain[n], noise[n]. Plant._output is the same model in numpy (the Python-kernel path). */
void sg_sense(int n, const double *gp, const double *S, const double *GS, const double *sens, double vcc,
              double v_min, double v_max, const double *z, int supply, double *out) {
    const double *off = sens, *gain = sens + n, *noise = sens + 2 * n;
    double ps = pressure_abs(GS[GS_MS], gp[G_VS], gp) - gp[G_PATM], v;
    int c;
    for (c = 0; c < n; c++) {
        const double *s = S + c * NS;
        v = vcc * (off[c] + gain[c] * s[S_PLAG]) + z[c] * noise[c];
        v = v < v_min ? v_min : v;
        out[c] = v > v_max ? v_max : v;
        out[n + c] = s[S_P];
        out[2 * n + c] = s[S_TH];
    }
    out[3 * n] = ps;
    if (supply) {
        v = vcc * (off[0] + gain[0] * ps) + z[n] * noise[0];
        v = v < v_min ? v_min : v;
        out[3 * n + 1] = v > v_max ? v_max : v;
    } else {
        out[3 * n + 1] = NAN;
    }
}
