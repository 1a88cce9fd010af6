/* Truth plant of the diagnosis validation: the nominal pneumatics and finger dynamics of softgrip.plant
 * (same equations, fixed 0.1 ms Euler steps) plus hidden effects written in a different or higher-fidelity
 * form than the diagnosis candidates (distributed tube line, coil current model, laminar leak, heat transfer,
 * Prony creep, Bouc-Wen hysteresis, ...), sampled by an ideal 10-bit ADC at the 1 kHz tick. The firmware's own
 * valve driver and sensor path (softgrip.firmware_rules) run around it in truth.py.
 * Parameter layout: synth/truth_layout.py. Built and loaded by synth/truth_build.py. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "pneumatics.h"  /* from host/softgrip/plant */

/* nominal plant arrays: plant_layout.h (generated from softgrip.plant.layout), included by pneumatics.h */
/* truth per-channel parameters */
enum { TP_DV, TP_GAIN, TP_LAG1, TP_LAG2, TP_COIL_TAU, TP_COIL_ON, TP_COIL_OFF, TP_CSUP_F, TP_BSUP, TP_CEXH_F,
       TP_TUBE_N, TP_TUBE_VOL, TP_TUBE_C, TP_VALVE_C, TP_VALVE_CE, TP_LEAK_K, TP_THERM_TAU,
       TP_CG1, TP_CG2, TP_CG3, TP_CT1, TP_CT2, TP_CT3, TP_HYST_Z, TP_PAYLOAD_A, TP_DRIFT_K, TP_DRIFT_TAU,
       TP_XTALK, TP_CRACK, TP_PHASE, TP_TUBE_VT, TP_PAYLOAD_M, NTP };
/* truth global parameters */
enum { TG_SAG_PUMP, TG_SAG_COIL, TG_SAG_TAU, TG_PUMP_F, TG_PUMP_ALPHA, TG_PUMP_PMAX_F, TG_VREF, TG_H,
       TG_ZERO, TG_SLOPE, TG_T0, NTG };
#define MAXSEG 8
#define MAXCH 8
#define R_AIR 287.05
#define CV 717.6
#define CP 1004.6

/* polytropic absolute pressure of mass m in volume v (the plant's law) */
static double poly_p(double m, double v, const double *gp) {
    return gp[G_PATM] * pow(m / (v * gp[G_RHO_A]), gp[G_K]);
}

typedef struct {
    double m, tg, th, om, lag1, lag2, coil_i, coil_t, tcoil, z, cr[3], seg[MAXSEG], pg, vprev;
    int cmd, act;
} Chan;

/* Runs n_ticks ticks of 1 ms with the valve states coils[tick * n + c] (the firmware's driver, computed by the
 * caller with softgrip.firmware_rules); writes per tick the 10-bit readings the firmware samples at the tick's
 * start (o_raw[tick * (n + 1) + c], the supply sensor last), the finger angle and the true gauge pressure. */
int truth_run(int n, int n_ticks, const double *P, const double *GP, const double *T, const double *TP,
              const double *TG, const double *coils_in, const double *pump, const double *noise,
              double *o_raw, double *o_th, double *o_true) {
    Chan ch[MAXCH];
    double ms, rail = 1.0, h = TG[TG_H], patm = GP[G_PATM], rho_anr = GP[G_RHO_ANR], rl = GP[G_RLAM];
    double pslag = 0.0, t0 = TG[TG_T0];
    int nsub = (int)(0.001 / h + 0.5), k, c, j;
    if (n > MAXCH) return -1;
    memset(ch, 0, sizeof ch);
    for (c = 0; c < n; c++) {
        const double *p = P + c * NP, *tp = TP + c * NTP;
        int nseg = (int)tp[TP_TUBE_N];
        double vch = p[V0] - (nseg > 0 ? tp[TP_TUBE_VT] : 0.0);
        ch[c].m = GP[G_RHO_A] * vch;
        ch[c].tg = t0;
        ch[c].tcoil = 0.0;
        for (j = 0; j < nseg; j++) ch[c].seg[j] = GP[G_RHO_A] * tp[TP_TUBE_VOL] / nseg;
        ch[c].coil_t = 1.0;
    }
    ms = GP[G_RHO_A] * GP[G_VS];
    for (k = 0; k < n_ticks; k++) {
        double pmp = pump[k], coils = 0.0, vclean[MAXCH];
        /* the firmware samples the sensors (10 bit against vref) at the tick's start, then drives the coils */
        for (c = 0; c < n; c++) {
            const double *tp = TP + c * NTP;
            double pin = (tp[TP_LAG1] > 0.0) ? ch[c].lag2 : ch[c].lag1;
            vclean[c] = 5.0 * rail * (TG[TG_ZERO] + TG[TG_SLOPE] * tp[TP_GAIN] * pin) + tp[TP_DV];
        }
        for (c = 0; c <= n; c++) {
            double v, raw;
            if (c < n) {
                const double *tp = TP + c * NTP;
                v = vclean[c];
                if (tp[TP_XTALK] != 0.0 && c > 0) v += tp[TP_XTALK] * (vclean[c - 1] - vclean[c]);
            } else {
                v = 5.0 * rail * (TG[TG_ZERO] + TG[TG_SLOPE] * pslag);
            }
            v += noise[(size_t)k * (n + 1) + c];
            raw = floor(v / TG[TG_VREF] * 1024.0 + 0.5);  /* datasheet ideal ADC: first step at 0.5 LSB */
            if (raw < 0) raw = 0;
            if (raw > 1023) raw = 1023;
            o_raw[(size_t)k * (n + 1) + c] = raw;
        }
        for (c = 0; c < n; c++) {
            ch[c].cmd = coils_in[(size_t)k * n + c] > 0.5;
            coils += ch[c].cmd;
            o_th[(size_t)k * n + c] = ch[c].th;
            o_true[(size_t)k * n + c] = ch[c].pg;
        }
        /* physics over the tick */
        for (j = 0; j < nsub; j++) {
            double ps = poly_p(ms, GP[G_VS], GP), back, q, draw = 0.0, rail_t;
            back = (ps - patm) / (GP[G_PMAX] * TG[TG_PUMP_PMAX_F]);
            if (back > 1.0) back = 1.0;
            if (back < 0.0) back = 0.0;
            q = rho_anr * GP[G_QFREE] * GP[G_PUMP_SCALE] * TG[TG_PUMP_F] * pmp * (1.0 - pow(back, TG[TG_PUMP_ALPHA]));
            if (q < 0.0) q = 0.0;
            rail_t = 1.0 - TG[TG_SAG_PUMP] * pmp - TG[TG_SAG_COIL] * coils;
            rail += (rail_t - rail) * (TG[TG_SAG_TAU] > 0.0 ? h / (TG[TG_SAG_TAU] + h) : 1.0);
            pslag += (ps - patm - pslag) * (1.0 - exp(-h / GP[G_TAU]));
            for (c = 0; c < n; c++) {
                const double *p = P + c * NP, *tp = TP + c * NTP;
                Chan *s = &ch[c];
                int nseg = (int)tp[TP_TUBE_N], open;
                double v, pc, pg, fin = 0.0, fout = 0.0, thq, target, drift = 1.0, cs, ce, bs, vch, dv;
                /* valve: nominal timer delays, or a coil current with pull-in / drop-out thresholds */
                if (tp[TP_COIL_TAU] > 0.0) {
                    s->coil_i += ((double)s->cmd - s->coil_i) * h / tp[TP_COIL_TAU];
                    if (!s->act && s->coil_i >= tp[TP_COIL_ON]) s->act = 1;
                    if (s->act && s->coil_i <= tp[TP_COIL_OFF]) s->act = 0;
                } else {
                    if ((double)s->cmd != s->coil_i) { s->coil_i = s->cmd; s->coil_t = 0.0; }
                    s->coil_t += h;
                    if (s->act != s->cmd && s->coil_t >= (s->cmd ? p[D_ON] : p[D_OFF]) - 1e-9) s->act = s->cmd;
                }
                open = p[STUCK_SUP] >= 0.0 ? p[STUCK_SUP] > 0.5 : s->act;
                if (tp[TP_DRIFT_K] > 0.0) {
                    s->tcoil += h / tp[TP_DRIFT_TAU] * ((double)s->cmd - s->tcoil);
                    drift = 1.0 - tp[TP_DRIFT_K] * s->tcoil;
                }
                vch = p[V0] - (nseg > 0 ? tp[TP_TUBE_VT] : 0.0);
                v = vch + p[DV_DTH] * s->th + p[DV_DP] * s->pg;
                if (v < 0.5 * vch) v = 0.5 * vch;
                if (tp[TP_THERM_TAU] > 0.0) pc = s->m * R_AIR * s->tg / v;
                else pc = poly_p(s->m, v, GP);
                pg = pc - patm;
                bs = tp[TP_BSUP] >= 0.0 ? tp[TP_BSUP] : p[B_SUP];
                if (nseg > 0) {
                    /* distributed line: valve -> seg0 -> ... -> seg[n-1] -> chamber */
                    double pseg[MAXSEG], fl[MAXSEG + 1], vs = tp[TP_TUBE_VOL] / nseg;
                    int i;
                    for (i = 0; i < nseg; i++) pseg[i] = poly_p(s->seg[i], vs, GP);
                    cs = tp[TP_VALVE_C] * tp[TP_CSUP_F] * drift;
                    ce = tp[TP_VALVE_CE] * tp[TP_CEXH_F];
                    if (open) fl[0] = iso_flow(cs, bs, ps, pseg[0], rho_anr, rl);
                    else {
                        fl[0] = -iso_flow(ce, p[B_VENT], pseg[0], patm, rho_anr, rl);
                        if (tp[TP_CRACK] > 0.0 && pseg[0] - patm < tp[TP_CRACK]) fl[0] = 0.0;
                    }
                    for (i = 1; i < nseg; i++) fl[i] = iso_flow(tp[TP_TUBE_C], 0.0, pseg[i - 1], pseg[i], rho_anr, 0.5);
                    fl[nseg] = iso_flow(tp[TP_TUBE_C], 0.0, pseg[nseg - 1], pc, rho_anr, 0.5);
                    for (i = 0; i < nseg; i++) {
                        s->seg[i] += h * (fl[i] - fl[i + 1]);
                        if (s->seg[i] < 1e-15) s->seg[i] = 1e-15;
                    }
                    if (fl[nseg] > 0) fin = fl[nseg]; else fout = -fl[nseg];
                    if (fl[0] > 0) draw += fl[0];
                } else {
                    cs = p[C_SUP] * tp[TP_CSUP_F] * drift;
                    ce = p[C_VENT] * tp[TP_CEXH_F];
                    if (open) { fin = iso_flow(cs, bs, ps, pc, rho_anr, rl); draw += fin; }
                    else if (!(tp[TP_CRACK] > 0.0 && pg < tp[TP_CRACK]))
                        fout += iso_flow(ce, p[B_VENT], pc, patm, rho_anr, rl);
                }
                fout += iso_flow(p[C_LEAK], p[B_LEAK], pc, patm, rho_anr, rl);
                if (tp[TP_LEAK_K] > 0.0) fout += tp[TP_LEAK_K] * (pc * pc - patm * patm);
                /* finger: quasi-static table, Prony creep, Bouc-Wen hysteresis, payload moment */
                thq = table_angle(T + c * TABLE_N, p[TABLE_DP], pg);
                target = thq;
                {
                    int i;
                    for (i = 0; i < 3; i++) {
                        double g = tp[TP_CG1 + i], tau = tp[TP_CT1 + i];
                        if (g > 0.0) { s->cr[i] += h / tau * (g * thq - s->cr[i]); target += s->cr[i]; }
                    }
                }
                if (tp[TP_HYST_Z] > 0.0) {
                    double dq = thq - s->vprev, zm = tp[TP_HYST_Z], bw = 1.0 / zm;
                    /* Bouc-Wen, n = 1, A = 1, beta = gamma = 1/(2 zmax): z saturates at +-zmax */
                    s->z += dq - 0.5 * bw * (fabs(dq) * s->z + dq * fabs(s->z));
                    target -= s->z;
                }
                s->vprev = thq;
                if (tp[TP_PAYLOAD_A] > 0.0) {
                    /* tip load on an arc mounted payload_m below the horizontal: its moment arm across gravity */
                    double th = s->th, m = tp[TP_PAYLOAD_M], lever;
                    if (fabs(th) > 1e-6) lever = cos(m) * sin(th) / th + sin(m) * (1.0 - cos(th)) / th;
                    else lever = cos(m) + sin(m) * 0.5 * th;
                    target -= tp[TP_PAYLOAD_A] * lever;
                }
                dv = p[DV_DTH] * s->om * h;
                s->om += h * (p[WN] * p[WN] * (target - s->th) - 2.0 * p[ZETA] * p[WN] * s->om);
                s->th += h * s->om;
                /* sensor: nominal first-order lag or two cascaded lags */
                if (tp[TP_LAG1] > 0.0) {
                    s->lag1 += (pg - s->lag1) * h / (tp[TP_LAG1] + h);
                    s->lag2 += (s->lag1 - s->lag2) * h / (tp[TP_LAG2] + h);
                } else s->lag1 += (pg - s->lag1) * (1.0 - exp(-h / GP[G_TAU]));
                if (tp[TP_THERM_TAU] > 0.0) {
                    double mcv = s->m * CV, dT;
                    dT = (fin * CP * t0 - fout * CP * s->tg - (fin - fout) * CV * s->tg - pc * dv / h
                          + mcv * (t0 - s->tg) / tp[TP_THERM_TAU]) / mcv;
                    s->tg += h * dT;
                }
                s->m += h * (fin - fout);
                if (s->m < 1e-15) s->m = 1e-15;
                s->pg = pg;
            }
            ms += h * (q - draw);
            if (ms < 1e-15) ms = 1e-15;
        }
    }
    return n_ticks;
}
