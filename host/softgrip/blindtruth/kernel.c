/* Blind validation truth: a gripper rig (supply, valves, tubes, chambers, fingers, sensors) and a board
   running the documented firmware rules, integrated over one log.  Written from a physics description and
   docs/firmware.md alone; shares no code with the project's plant or diagnosis. */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "rig.h"

#define R_GAS 287.05
#define GAM 1.4
#define RHO_ANR 1.185
#define PR_LAM 0.99          /* above this pressure ratio a nozzle is taken as laminar (finite slope) */
#define N_FINGER 16

typedef struct {
    double p[BT_NSEG + 1];   /* Pa abs: tube nodes then the chamber */
    double m_ch, t_ch;
    double xs, xe;           /* armature openings 0..1 */
    int coil_s, coil_e, stuck;
    double ts, te;           /* s since the coil last switched */
    double th, om, q[2], z;  /* finger */
    double v1, v2a, v2b;     /* sensor output stages, fraction of Vs */
    double spike;            /* counts added to the next ADC sample */
    int count;               /* last ADC sample */
    int64_t filt;            /* Q6 counts with an 8-bit fraction, scaled by 256 */
    int filt_init;
    int mode;
    double cmd;              /* DUTY value or PID target */
    double sp, integ, prev_meas, u;
    int on_s, on_e;          /* latched on-ticks */
    double gravity;
} ChanState;

static uint64_t rng_state;

// Returns a uniform number in [0, 1) (xorshift64*).
static double urand(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (double)((rng_state * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

// Returns a standard normal number (Box-Muller).
static double nrand(void)
{
    double u1 = urand(), u2 = urand();
    if (u1 < 1e-300) u1 = 1e-300;
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

// Mass flow (kg/s, a -> b positive) through an isentropic nozzle of area A; returns the secant m / (pa - pb).
static double nozzle(double area, double pa, double pb, double ta, double tb, double *flow)
{
    double pu, pd, tu, sgn, m, pr;
    if (area <= 0.0) { *flow = 0.0; return 0.0; }
    if (pa >= pb) { pu = pa; pd = pb; tu = ta; sgn = 1.0; } else { pu = pb; pd = pa; tu = tb; sgn = -1.0; }
    pr = pd / pu;
    if (pr <= 0.5282817877) {
        m = area * pu * sqrt(GAM / (R_GAS * tu)) * 0.5787047;
    } else {
        double prl = pr > PR_LAM ? PR_LAM : pr, lp = log(prl);
        double a = exp(lp * (2.0 / GAM)), b = a * exp(lp * ((GAM - 1.0) / GAM));
        m = area * pu * sqrt(2.0 * GAM / ((GAM - 1.0) * R_GAS * tu) * (a - b));
        if (pr > PR_LAM) m *= (1.0 - pr) / (1.0 - PR_LAM);
    }
    *flow = sgn * m;
    if (pu - pd > 1e-6 * pu) return m / (pu - pd);
    {   /* laminar limit */
        double lp = log(PR_LAM), a = exp(lp * (2.0 / GAM)), b = a * exp(lp * ((GAM - 1.0) / GAM));
        return area * sqrt(2.0 * GAM / ((GAM - 1.0) * R_GAS * tu) * (a - b)) / (1.0 - PR_LAM);
    }
}

// Secant conductance m / dp of a path with dp = a m + b m|m| (laminar plus quadratic loss).
static double quad_path(double a, double b, double dp)
{
    double adp = fabs(dp);
    if (b <= 0.0) return a > 0.0 ? 1.0 / a : 0.0;
    return 2.0 / (a + sqrt(a * a + 4.0 * b * adp));
}

// Generalised gravity torque on a constant-curvature finger of bending angle th (own mass and tip mass).
static double gravity_torque(const BtChan *c, double th)
{
    double ds = c->length / N_FINGER, a = c->bend_sign * th / c->length, dy = 0.0, grad = 0.0;
    int i;
    for (i = 0; i < N_FINGER; i++) {
        double s = (i + 0.5) * ds, phi = c->phi0 + a * s;
        double inc = cos(phi) * c->bend_sign * s / c->length * ds;
        grad += c->mass / N_FINGER * (dy + 0.5 * inc);
        dy += inc;
    }
    grad += c->m_tip * dy;
    return -9.81 * grad;
}

// On-ticks latched at a PWM period start for duty d, keeping every pulse at least min_pulse long.
static int latch(double d, int period, int minp)
{
    int n;
    if (d <= 0.0) return 0;
    if (d >= 1.0) return period;
    n = (int)floor(d * period + 0.5);
    if (minp > period / 2) minp = period / 2;
    if (n < minp) n = (2 * n >= minp) ? minp : 0;
    if (n < period && period - n < minp) n = (2 * (period - n) >= minp) ? period - minp : period;
    return n;
}

// Elastic torque of the finger: stiffening towards the limiting angle th_lim.
static double elastic(const BtChan *c, double th)
{
    double x = th / c->th_lim;
    return c->k0 * th / (1.0 - x * x);
}

// Chamber volume (m^3) and its compliance dV/dp (m^3/Pa) at gauge pressure pg and angle th.
static double chamber_volume(const BtChan *c, double pg, double th, double *compliance)
{
    double v = c->v0 + c->gv * th + c->c_wall * pg, cc = c->c_wall;
    if (c->bulge_c > 0.0) {
        double w = 10e3, x = (pg - c->bulge_p) / w;
        double sig = 1.0 / (1.0 + exp(-x));
        v += c->bulge_c * w * (x > 30 ? x : log1p(exp(x)));
        cc += c->bulge_c * sig;
    }
    if (v < 0.3 * c->v0) v = 0.3 * c->v0;
    *compliance = cc;
    return v;
}

// Takes the new node pressures of one channel, then advances its chamber mass, finger and sensor by dt.
static void advance_channel(const BtChan *c2, ChanState *y, const double *sr, const double *sc, double p_man,
                            double g_last, double g_leak, double patm, double dt, double t, int sample)
{
    double mflow, cmp, vnew, pgn, tq;
    int j, i;
    for (j = 0; j <= BT_NSEG; j++) y->p[j] = sr[j] + sc[j] * p_man;
    mflow = g_last * (y->p[BT_NSEG - 1] - y->p[BT_NSEG]) - g_leak * (y->p[BT_NSEG] - patm);
    y->m_ch += dt * mflow;
    pgn = y->p[BT_NSEG] - patm;
    vnew = chamber_volume(c2, pgn, y->th, &cmp);
    if (y->m_ch < 1e-12) y->m_ch = 1e-12;
    y->t_ch = y->p[BT_NSEG] * vnew / (y->m_ch * R_GAS);
    if (y->t_ch < 200.0) y->t_ch = 200.0;
    if (y->t_ch > 500.0) y->t_ch = 500.0;
    /* finger: rotational spring-mass, Prony branches, Bouc-Wen element, gravity */
    tq = pgn * c2->gv - elastic(c2, y->th) - c2->damping * y->om + y->gravity;
    for (i = 0; i < 2; i++)
        if (c2->prony_k[i] > 0) {
            tq -= c2->prony_k[i] * (y->th - y->q[i]);
            y->q[i] += dt / (c2->prony_tau[i] + dt) * (y->th - y->q[i]);
        }
    if (c2->bw_k > 0) {
        double zn = pow(fabs(y->z) / c2->bw_zmax, c2->bw_n);
        tq -= c2->bw_k * y->z;
        y->z += dt * y->om * (1.0 - (y->om * y->z > 0 ? zn : 0.0));
        if (y->z > c2->bw_zmax) y->z = c2->bw_zmax;
        if (y->z < -c2->bw_zmax) y->z = -c2->bw_zmax;
    }
    y->om += dt * tq / c2->inertia;
    y->th += dt * y->om;
    if (y->th > 0.97 * c2->th_lim) { y->th = 0.97 * c2->th_lim; if (y->om > 0) y->om = 0; }
    if (y->th < -0.97 * c2->th_lim) { y->th = -0.97 * c2->th_lim; if (y->om < 0) y->om = 0; }
    /* sensor: MPX-type first-order lag, optional two-pole lag, warm-up drift, noise, 10-bit ADC */
    {
        double ps = y->p[c2->sense_at_valve ? 0 : BT_NSEG] - patm;
        double zero = c2->s_zero + (c2->drift_amp != 0 ? c2->drift_amp * (1.0 - exp(-t / c2->drift_tau)) : 0.0);
        double vt = zero + c2->s_slope * ps;
        y->v1 += (1.0 - exp(-dt / c2->s_tau)) * (vt - y->v1);
        if (c2->s_tau2 > 0) {
            double b = 1.0 - exp(-dt / c2->s_tau2);
            y->v2a += b * (y->v1 - y->v2a);
            y->v2b += b * (y->v2a - y->v2b);
        } else y->v2a = y->v2b = y->v1;
        if (sample) {
            double v = y->v2b + c2->s_noise * nrand();
            int cnt = (int)floor(1024.0 * v + y->spike);
            y->spike = 0.0;
            y->count = cnt < 0 ? 0 : (cnt > 1023 ? 1023 : cnt);
        }
    }
}

// Simulates one log tick by tick; cmd_mode -1 = no host command this tick. Returns 0.
int bt_run(const BtRig *rig, const int32_t *cmd_mode, const double *cmd_val, double *out, double *gout)
{
    ChanState st[BT_MAXCH];
    const int nch = rig->nch, nsub = rig->n_sub, period = rig->period_ticks;
    const double dt_tick = 1e-3, dt = dt_tick / nsub, patm = rig->p_atm, tw = rig->temp;
    const int sample_sub = nsub - (int)(0.3e-3 / dt + 0.5);
    double p_man = patm, p_tank = patm, omega = 0.0, p_pilot, xr = 0.0, idle_t = 1e9, sup_meas = 0.0;
    int pump_on = 0, k, c, j, s;
    rng_state = rig->seed * 2654435761ULL + 88172645463325252ULL;
    if (rng_state == 0) rng_state = 1;
    p_pilot = rig->p_set;
    if (rig->supply_kind == 1) { p_man = p_tank = patm + rig->p_set; }

    memset(st, 0, sizeof st);
    for (c = 0; c < nch; c++) {
        const BtChan *ch = &rig->ch[c];
        double cc;
        ChanState *x = &st[c];
        for (j = 0; j <= BT_NSEG; j++) x->p[j] = patm;
        x->t_ch = tw;
        x->m_ch = patm * chamber_volume(ch, 0.0, 0.0, &cc) / (R_GAS * tw);
        x->xe = ch->pair22 ? 0.0 : 1.0;
        x->ts = x->te = 1.0;
        x->v1 = x->v2a = x->v2b = ch->s_zero;
        x->count = (int)floor(1024.0 * ch->s_zero);
        x->mode = 0;
        /* settle the finger under gravity at rest */
        for (j = 0; j < 200; j++) {
            double g = gravity_torque(ch, x->th);
            double tau = g, kk = ch->k0;
            x->th += 0.5 * (tau - elastic(ch, x->th)) / kk;
            if (x->th > 0.95 * ch->th_lim) x->th = 0.95 * ch->th_lim;
            if (x->th < -0.95 * ch->th_lim) x->th = -0.95 * ch->th_lim;
        }
        x->q[0] = x->q[1] = x->th;
        x->m_ch = patm * chamber_volume(ch, 0.0, x->th, &cc) / (R_GAS * tw);
    }

    for (k = 0; k < rig->n_ticks; k++) {
        int demand = 0;
        double t_now = rig->t0 + k * dt_tick;
        /* ---- board tick ---- */
        for (c = 0; c < nch; c++) {
            const BtChan *ch = &rig->ch[c];
            ChanState *x = &st[c];
            int32_t m = cmd_mode[k * nch + c];
            int64_t xq = (int64_t)x->count << 14;
            double meas, ds, de, umin;
            int alpha = (int)ch->filter_alpha, pos, coil_s, coil_e;
            if (!x->filt_init) { x->filt = xq; x->filt_init = 1; }
            else x->filt += (alpha * (xq - x->filt)) >> 8;
            meas = (((double)(x->filt >> 8) / 65536.0 - ch->set_zero) / ch->set_slope) * ch->cal_gain + ch->cal_offset;
            if (m >= 0) {
                double v = cmd_val[k * nch + c];
                if (m == 3 || m == 4) {
                    if (x->mode != 3 && x->mode != 4) { x->integ = 0.0; x->prev_meas = meas; }
                    v = v < 0 ? 0 : (v > ch->p_max ? ch->p_max : v);
                    x->sp = (m == 3 && ch->rate_limit > 0.0) ? meas : v;
                } else if (m == 1) {
                    v = floor(v * 1e4 + 0.5) * 1e-4;
                    v = v < 0 ? 0 : (v > 1 ? 1 : v);
                }
                x->mode = m;
                x->cmd = v;
            }
            umin = rig->exhaust_valves ? -1.0 : 0.0;
            if (x->mode == 3 || x->mode == 4) {
                double e, pterm, dterm, ff, uu;
                if (x->mode == 3 && ch->rate_limit > 0.0) {
                    double step = ch->rate_limit * dt_tick;
                    if (x->sp < x->cmd - step) x->sp += step;
                    else if (x->sp > x->cmd + step) x->sp -= step;
                    else x->sp = x->cmd;
                } else x->sp = x->cmd;
                e = x->sp - meas;
                pterm = ch->kp * e;
                dterm = -ch->kd * (meas - x->prev_meas) / dt_tick;
                ff = ch->kff * x->sp;
                uu = pterm + x->integ + dterm + ff;
                if (!((uu >= 1.0 && e > 0) || (uu <= umin && e < 0))) x->integ += ch->ki * e * dt_tick;
                if (x->integ > 1.0) x->integ = 1.0;
                if (x->integ < umin) x->integ = umin;
                uu = pterm + x->integ + dterm + ff;
                x->u = uu > 1.0 ? 1.0 : (uu < umin ? umin : uu);
                x->prev_meas = meas;
                ds = x->u > 0 ? x->u : 0.0;
                de = x->u < 0 ? -x->u : 0.0;
            } else if (x->mode == 1) {
                x->u = x->cmd; ds = x->cmd; de = 0.0;
            } else {
                x->u = 0.0; ds = 0.0; de = rig->exhaust_valves ? 1.0 : 0.0;
            }
            pos = ((k - (int)ch->phase) % period + period) % period;
            if (pos == 0) {
                x->on_s = latch(ds, period, (int)ch->min_pulse_ticks);
                x->on_e = latch(de, period, (int)ch->min_pulse_ticks);
            }
            coil_s = ds <= 0.0 ? 0 : (ds >= 1.0 ? 1 : pos < x->on_s);
            coil_e = de <= 0.0 ? 0 : (de >= 1.0 ? 1 : pos < x->on_e);
            if (!rig->exhaust_valves) coil_e = 0;
            if (coil_s || x->u > 0) demand = 1;
            /* coil edges: EMI and sticking */
            if (coil_s != x->coil_s || coil_e != x->coil_e) {
                for (j = 0; j < nch; j++)
                    if (rig->ch[j].emi_prob > 0 && urand() < rig->ch[j].emi_prob)
                        st[j].spike += (urand() < 0.5 ? -1 : 1) * rig->ch[j].emi_amp * (0.5 + 0.5 * urand());
            }
            if (coil_s != x->coil_s) {
                x->ts = 0.0;
                x->stuck = coil_s && ch->stick_prob > 0 && urand() < ch->stick_prob;
            }
            if (coil_e != x->coil_e) x->te = 0.0;
            x->coil_s = coil_s;
            x->coil_e = coil_e;
            {
                double *o = out + ((size_t)k * nch + c) * BT_NOUT;
                double pt = floor(meas / 32.0 + 0.5) * 32.0;
                if (pt > 32767 * 32.0) pt = 32767 * 32.0;
                if (pt < -32768 * 32.0) pt = -32768 * 32.0;
                o[0] = pt;
                o[1] = (x->mode == 3 || x->mode == 4) ? floor(x->sp / 32.0 + 0.5) * 32.0 : 0.0;
                o[2] = floor(ds * 1e4 + 0.5) * 1e-4;
                o[3] = ds <= 0 ? 0.0 : (ds >= 1 ? 1.0 : (double)x->on_s / period);
                o[4] = rig->exhaust_valves ? floor(de * 1e4 + 0.5) * 1e-4 : 0.0;
                o[5] = rig->exhaust_valves ? (de <= 0 ? 0.0 : (de >= 1 ? 1.0 : (double)x->on_e / period)) : 0.0;
                o[6] = x->mode;
                o[7] = x->th;
                o[8] = x->p[ch->sense_at_valve ? 0 : BT_NSEG] - patm;
            }
            x->gravity = gravity_torque(ch, x->th);
        }
        /* pump on demand */
        if (k % 5 == 0) {
            double v = rig->sup_zero + rig->sup_slope * (p_man - patm) + rig->sup_noise * nrand();
            int cnt = (int)floor(1024.0 * v);
            cnt = cnt < 0 ? 0 : (cnt > 1023 ? 1023 : cnt);
            sup_meas = ((cnt / 1024.0) - rig->sup_set_zero) / rig->sup_set_slope;
        }
        if (demand) idle_t = 0.0; else idle_t += dt_tick;
        {
            int window = demand || idle_t < rig->pump_idle, was = pump_on;
            if (!rig->supply_fitted) pump_on = window;
            else if (!window) pump_on = 0;
            else if (sup_meas < rig->supply_on) pump_on = 1;
            else if (sup_meas > rig->supply_off) pump_on = 0;
            if (pump_on != was)
                for (j = 0; j < nch; j++)
                    if (rig->ch[j].emi_prob > 0 && urand() < rig->ch[j].emi_prob)
                        st[j].spike += (urand() < 0.5 ? -1 : 1) * rig->ch[j].emi_amp * (0.5 + 0.5 * urand());
        }
        gout[k * BT_NGOUT + 0] = pump_on;
        gout[k * BT_NGOUT + 1] = rig->supply_fitted ? floor(sup_meas / 32.0 + 0.5) * 32.0 : 0.0;
        gout[k * BT_NGOUT + 2] = p_tank - patm;
        gout[k * BT_NGOUT + 3] = p_man - patm;

        /* ---- plant over the tick ---- */
        for (s = 0; s < nsub; s++) {
            double t = t_now + s * dt, m_pump = 0.0, g_reg = 0.0, p_src = patm;
            double xr0[BT_MAXCH], xc0[BT_MAXCH], gv_link[BT_MAXCH];
            double sol_r[BT_MAXCH][BT_NSEG + 1], sol_c[BT_MAXCH][BT_NSEG + 1];
            double g_ht, kh, kt, a11, a12, a21, a22, b1, b2, det, sum_g = 0.0, sum_gx = 0.0;
            double g_last[BT_MAXCH], g_lk[BT_MAXCH];
            if (rig->supply_kind == 0) {
                double vb = rig->v_batt - rig->batt_drain * t, d = pump_on ? rig->pump_duty : 0.0, cur, torque, eta;
                if (vb < rig->batt_min) vb = rig->batt_min;
                cur = (d * vb - rig->motor_k * omega) / (rig->motor_r + d * d * rig->r_batt);
                if (cur < 0 || d <= 0) cur = 0.0;
                torque = rig->motor_k * cur - rig->motor_b * omega
                         - (omega > 0 ? rig->motor_tc + rig->disp * (p_tank - patm) * rig->load_frac : 0.0);
                omega += dt * torque / rig->motor_j;
                if (omega < 0) omega = 0.0;
                eta = 1.0 - rig->eps * (pow(p_tank / patm, 1.0 / rig->n_poly) - 1.0);
                if (eta < 0) eta = 0.0;
                m_pump = patm / (R_GAS * tw) * rig->disp * omega * eta;
            } else {
                double target, fl;
                p_pilot += (rig->p_set - p_pilot) * dt / (rig->reg_tau + dt);
                target = rig->reg_kx * (p_pilot - (p_tank - patm));
                target = target > 1 ? 1 : (target < -1 ? -1 : target);
                xr += (target - xr) * dt / (rig->reg_tau_valve + dt);
                if (xr > 0) { g_reg = nozzle(rig->reg_area * xr, patm + rig->p_line, p_tank, tw, tw, &fl); p_src = patm + rig->p_line; }
                else { g_reg = nozzle(rig->reg_exh_area * -xr, p_tank, patm, tw, tw, &fl); p_src = patm; }
            }
            for (c = 0; c < nch; c++) {
                const BtChan *ch = &rig->ch[c];
                ChanState *x = &st[c];
                double lo[BT_NSEG + 1], di[BT_NSEG + 1], up[BT_NSEG + 1], rr[BT_NSEG + 1], rc[BT_NSEG + 1];
                double gl[BT_NSEG], kn[BT_NSEG + 1], fl, g_exh, g_leak = 0.0, ktw;
                double area_t = 0.785398163 * ch->tube_d * ch->tube_d, seg = ch->tube_len / BT_NSEG;
                double vnode = area_t * seg, comp, vch, veff, pg, kin, kout, src;
                int n = BT_NSEG + 1;
                /* armatures */
                x->ts += dt; x->te += dt;
                if (x->coil_s && !x->stuck) { if (x->ts >= ch->on_dead) x->xs += dt / ch->on_stroke; }
                else if (!x->coil_s) { if (x->ts >= ch->off_dead) x->xs -= dt / ch->off_stroke; }
                x->xs = x->xs < 0 ? 0 : (x->xs > 1 ? 1 : x->xs);
                if (ch->pair22) {
                    if (x->coil_e) { if (x->te >= ch->xon_dead) x->xe += dt / ch->xon_stroke; }
                    else if (x->te >= ch->xoff_dead) x->xe -= dt / ch->xoff_stroke;
                    x->xe = x->xe < 0 ? 0 : (x->xe > 1 ? 1 : x->xe);
                } else x->xe = 1.0 - x->xs;
                gv_link[c] = nozzle(ch->area_sup * x->xs, p_man, x->p[0], tw, tw, &fl);
                g_exh = nozzle(ch->area_exh * x->xe, x->p[0], patm, tw, tw, &fl);
                for (j = 0; j < BT_NSEG; j++) {
                    double pm = 0.5 * (x->p[j] + x->p[j + 1]), rho = pm / (R_GAS * tw), ar = area_t;
                    double a, b;
                    if (j == BT_NSEG / 2 && ch->kink_factor < 1.0) {
                        double w = 1.0 / (1.0 + exp(-(x->th - ch->kink_theta) / 0.05));
                        ar = area_t * (1.0 - (1.0 - ch->kink_factor) * w);
                    }
                    a = 128.0 * 1.81e-5 * seg / (3.14159265 * ch->tube_d * ch->tube_d * ch->tube_d * ch->tube_d) / rho
                        * (area_t / ar) * (area_t / ar);
                    b = (ch->tube_f * seg / ch->tube_d) / (2.0 * rho * ar * ar);
                    if (j == BT_NSEG / 2 && ar < area_t) b += 0.5 / (rho * ar * ar);   /* kink: orifice loss */
                    gl[j] = quad_path(a, b, x->p[j] - x->p[j + 1]);
                }
                pg = x->p[BT_NSEG] - patm;
                vch = chamber_volume(ch, pg, x->th, &comp);
                veff = vch + GAM * x->p[BT_NSEG] * comp;
                if (ch->leak_a > 0 || ch->leak_b > 0)
                    g_leak = quad_path(ch->leak_a / RHO_ANR, ch->leak_b / (RHO_ANR * RHO_ANR), pg);
                ktw = R_GAS * tw / vnode;
                for (j = 0; j < BT_NSEG; j++) kn[j] = ktw;
                /* tridiagonal: (1 + dt sum K g) p_i - dt K g p_nb = p_i + dt src */
                for (j = 0; j < n; j++) { lo[j] = up[j] = 0.0; di[j] = 1.0; rr[j] = x->p[j]; rc[j] = 0.0; }
                di[0] += dt * kn[0] * (gv_link[c] + g_exh);
                rr[0] += dt * kn[0] * g_exh * patm;
                rc[0] = dt * kn[0] * gv_link[c];
                for (j = 0; j < BT_NSEG - 1; j++) {
                    di[j] += dt * kn[j] * gl[j];  up[j] = -dt * kn[j] * gl[j];
                    di[j + 1] += dt * kn[j + 1] * gl[j];  lo[j + 1] = -dt * kn[j + 1] * gl[j];
                }
                j = BT_NSEG - 1;   /* last tube node <-> chamber */
                kin = GAM * R_GAS * (x->p[j] >= x->p[BT_NSEG] ? tw : x->t_ch) / veff;
                kout = GAM * R_GAS * x->t_ch / veff;
                di[j] += dt * kn[j] * gl[j];  up[j] = -dt * kn[j] * gl[j];
                di[BT_NSEG] += dt * kin * gl[j];  lo[BT_NSEG] = -dt * kin * gl[j];
                di[BT_NSEG] += dt * kout * g_leak;
                rr[BT_NSEG] += dt * kout * g_leak * patm;
                src = (-GAM * x->p[BT_NSEG] * ch->gv * x->om + (GAM - 1.0) * ch->ha * (tw - x->t_ch)) / veff;
                rr[BT_NSEG] += dt * src;
                /* Thomas, two right-hand sides */
                for (j = 1; j < n; j++) {
                    double w = lo[j] / di[j - 1];
                    di[j] -= w * up[j - 1];
                    rr[j] -= w * rr[j - 1];
                    rc[j] -= w * rc[j - 1];
                }
                sol_r[c][n - 1] = rr[n - 1] / di[n - 1];
                sol_c[c][n - 1] = rc[n - 1] / di[n - 1];
                for (j = n - 2; j >= 0; j--) {
                    sol_r[c][j] = (rr[j] - up[j] * sol_r[c][j + 1]) / di[j];
                    sol_c[c][j] = (rc[j] - up[j] * sol_c[c][j + 1]) / di[j];
                }
                xr0[c] = sol_r[c][0];
                xc0[c] = sol_c[c][0];
                sum_g += gv_link[c] * (1.0 - xc0[c]);
                sum_gx += gv_link[c] * xr0[c];
                g_last[c] = gl[BT_NSEG - 1];
                g_lk[c] = g_leak;
            }
            /* hub (manifold) and tank: 2x2 implicit step, then back-substitution */
            g_ht = quad_path(rig->man_a, rig->man_b, p_tank - p_man);
            kh = R_GAS * tw / rig->v_man;
            kt = R_GAS * tw / rig->v_tank;
            a11 = 1.0 + dt * kh * (sum_g + g_ht);  a12 = -dt * kh * g_ht;  b1 = p_man + dt * kh * sum_gx;
            a21 = -dt * kt * g_ht;  a22 = 1.0 + dt * kt * (g_ht + g_reg);
            b2 = p_tank + dt * kt * (g_reg * p_src + m_pump);
            det = a11 * a22 - a12 * a21;
            p_man = (b1 * a22 - a12 * b2) / det;
            p_tank = (a11 * b2 - a21 * b1) / det;
            for (c = 0; c < nch; c++)
                advance_channel(&rig->ch[c], &st[c], sol_r[c], sol_c[c], p_man, g_last[c], g_lk[c], patm, dt, t,
                                s == sample_sub);
        }
    }
    return 0;
}

// Size of the rig struct, so the Python mirror can check its layout.
int bt_sizeof_rig(void)
{
    return (int)sizeof(BtRig);
}
