/* Truth plant of the diagnosis validation: the nominal pneumatics and finger dynamics of softgrip.plant
 * (same equations, fixed 0.1 ms Euler steps) plus hidden effects written in a different or higher-fidelity
 * form than the diagnosis candidates (distributed tube line, coil current model, laminar leak, heat transfer,
 * Prony creep, Bouc-Wen hysteresis, ...), and the firmware's sensing and soft-PWM path at a 1 kHz tick.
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
       TP_XTALK, TP_CRACK, TP_PHASE, TP_TUBE_VT, NTP };
/* truth global parameters */
enum { TG_SAG_PUMP, TG_SAG_COIL, TG_SAG_TAU, TG_PUMP_F, TG_PUMP_ALPHA, TG_PUMP_PMAX_F, TG_VREF, TG_H,
       TG_PERIOD, TG_MINPULSE, TG_ALPHA, TG_DECIM, TG_SUPPLY, TG_ZERO, TG_SLOPE, TG_T0, NTG };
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
    double m, tg, th, om, lag1, lag2, coil_i, coil_t, tcoil, z, cr[3], seg[MAXSEG], y, pg, vprev;
    int cmd, act, drv_on, phase, on_ticks, since;
} Chan;

/* firmware valve_pwm.h on_ticks_fast: duty x round(period 65536 / 10000), rounded >> 16 */
static int on_ticks_for(double duty, int period, int mp) {
    int d = (int)(duty * 10000.0 + 0.5), on, off;
    long scale = (long)((float)period * (65536.0f / 10000.0f) + 0.5f);
    if (d > 10000) d = 10000;
    if (d < 0) d = 0;
    on = (int)(((long)d * scale + 0x8000L) >> 16);
    if (on > period) on = period;
    if (on > 0 && on < mp) on = (on * 2 >= mp) ? mp : 0;
    off = period - on;
    if (off > 0 && off < mp) on = (off * 2 >= mp) ? period - mp : period;
    return on;
}

/* firmware valve_pwm.cpp Driver::step (no hit-and-hold) */
static int pwm_step(Chan *c, double duty, int period, int mp) {
    int d = (int)(duty * 10000.0 + 0.5), want;
    if (c->phase >= period) c->phase = 0;
    if (c->phase == 0) c->on_ticks = on_ticks_for(duty, period, mp);
    if (d <= 0) want = 0;
    else if (d >= 10000) want = 1;
    else want = c->phase < c->on_ticks;
    c->phase++;
    if (want != c->drv_on && c->since >= mp) { c->drv_on = want; c->since = 0; }
    if (c->since < 60000) c->since++;
    return c->drv_on;
}

/* Runs n_ticks firmware ticks of 1 ms; every decim ticks writes a telemetry sample. */
int truth_run(int n, int n_ticks, const double *P, const double *GP, const double *T, const double *TP,
              const double *TG, const double *duty, const double *pump, const double *noise,
              double *o_p, double *o_th, double *o_ps, double *o_duty, double *o_true) {
    Chan ch[MAXCH];
    double ms, rail = 1.0, h = TG[TG_H], patm = GP[G_PATM], rho_anr = GP[G_RHO_ANR], rl = GP[G_RLAM];
    double ys = 0.0, pslag = 0.0, t0 = TG[TG_T0];
    int period = (int)TG[TG_PERIOD], mp = (int)TG[TG_MINPULSE], decim = (int)TG[TG_DECIM];
    int nsub = (int)(0.001 / h + 0.5), k, c, j, s_out = 0, primed = 0;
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
        ch[c].phase = (int)tp[TP_PHASE] % period;
        ch[c].since = 60000;
        ch[c].on_ticks = on_ticks_for(duty[c], period, mp);
        ch[c].coil_t = 1.0;
    }
    ms = GP[G_RHO_A] * GP[G_VS];
    for (k = 0; k < n_ticks; k++) {
        double pmp = pump[k], coils = 0.0, vclean[MAXCH];
        /* firmware: sample sensors (ADC, 10 bit against vref), filter, convert; then PWM */
        for (c = 0; c < n; c++) {
            const double *tp = TP + c * NTP;
            double pin = (tp[TP_LAG1] > 0.0) ? ch[c].lag2 : ch[c].lag1;
            vclean[c] = 5.0 * rail * (TG[TG_ZERO] + TG[TG_SLOPE] * tp[TP_GAIN] * pin) + tp[TP_DV];
        }
        for (c = 0; c < n; c++) {
            const double *tp = TP + c * NTP;
            double v = vclean[c], raw;
            if (tp[TP_XTALK] != 0.0 && c > 0) v += tp[TP_XTALK] * (vclean[c - 1] - vclean[c]);
            v += noise[(size_t)k * (n + 1) + c];
            raw = floor(v / TG[TG_VREF] * 1024.0 + 0.5);  /* datasheet ideal ADC: first step at 0.5 LSB */
            if (raw < 0) raw = 0;
            if (raw > 1023) raw = 1023;
            ch[c].y = primed ? ch[c].y + (raw - ch[c].y) * TG[TG_ALPHA] : raw;
        }
        if (TG[TG_SUPPLY] > 0.5) {
            double v = 5.0 * rail * (TG[TG_ZERO] + TG[TG_SLOPE] * pslag) + noise[(size_t)k * (n + 1) + n], raw;
            raw = floor(v / TG[TG_VREF] * 1024.0 + 0.5);  /* datasheet ideal ADC: first step at 0.5 LSB */
            if (raw < 0) raw = 0;
            if (raw > 1023) raw = 1023;
            ys = primed ? ys + (raw - ys) * TG[TG_ALPHA] : raw;
        }
        primed = 1;
        for (c = 0; c < n; c++) {
            ch[c].cmd = pwm_step(&ch[c], duty[(size_t)k * n + c], period, mp);
            coils += ch[c].cmd;
        }
        if (k % decim == 0) {
            for (c = 0; c < n; c++) {
                o_p[(size_t)s_out * n + c] = (ch[c].y / 1024.0 - TG[TG_ZERO]) / TG[TG_SLOPE];
                o_th[(size_t)s_out * n + c] = ch[c].th;
                o_duty[(size_t)s_out * n + c] = duty[(size_t)k * n + c];
                o_true[(size_t)s_out * n + c] = ch[c].pg;
            }
            o_ps[s_out] = TG[TG_SUPPLY] > 0.5 ? (ys / 1024.0 - TG[TG_ZERO]) / TG[TG_SLOPE] : 0.0;
            s_out++;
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
                    double th = s->th, lever = fabs(th) > 1e-6 ? (1.0 - cos(th)) / th : 0.5 * th;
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
    return s_out;
}
