/* Parameter layout shared by kernel.c and sim.py (ctypes mirrors these structs field for field). */
#ifndef BLINDTRUTH_RIG_H
#define BLINDTRUTH_RIG_H

#include <stdint.h>

#define BT_MAXCH 4
#define BT_NSEG 4          /* lumped tube nodes per channel (the chamber is one more node) */

typedef struct {
    /* valves */
    int32_t pair22;        /* 1: 2/2 supply + 2/2 exhaust valve, 0: one 3/2 valve */
    int32_t pad0;
    double area_sup;       /* m^2, effective nozzle area P->A */
    double area_exh;       /* m^2, effective nozzle area A->R (3/2) or of the exhaust valve (2/2) */
    double on_dead, on_stroke, off_dead, off_stroke;        /* s, supply (or 3/2) armature */
    double xon_dead, xon_stroke, xoff_dead, xoff_stroke;    /* s, exhaust valve armature (2/2) */
    double stick_prob;     /* probability that the supply armature sticks shut for a whole pulse */
    /* tube: valve port -> finger */
    double tube_len, tube_d, tube_f;
    double kink_theta, kink_factor;   /* the middle of the tube pinches to kink_factor of its area above kink_theta */
    /* chamber */
    double v0;             /* m^3, chamber at rest (airbags + passage + dead volume) */
    double gv;             /* m^3/rad, chamber growth with bending (virtual work: torque = p_gauge gv) */
    double c_wall;         /* m^3/Pa, ballooning of the walls */
    double bulge_p, bulge_c;          /* above bulge_p the walls add bulge_c (m^3/Pa) of compliance */
    double ha;             /* W/K, wall heat transfer */
    double leak_a, leak_b; /* dp = a Q + b Q|Q|, Q in m^3/s ANR (0,0 = tight) */
    /* finger */
    double inertia, damping, k0, th_lim;
    double prony_k[2], prony_tau[2];
    double bw_k, bw_zmax, bw_n;       /* Bouc-Wen hysteresis torque bw_k z, |z| <= bw_zmax */
    double mass, length, m_tip, phi0, bend_sign;
    /* sensor (true) */
    int32_t sense_at_valve;           /* 1: sensor on the valve port, 0: at the finger */
    int32_t pad1;
    double s_zero, s_slope, s_noise, s_tau;        /* fraction of Vs, per Pa, rms fraction, s */
    double s_tau2;                                  /* extra two-pole lag (s, 0 = none) */
    double drift_amp, drift_tau;                    /* zero warm-up drift, fraction of Vs */
    double emi_prob, emi_amp;                       /* spike per coil edge: probability, counts */
    /* firmware settings (what the board believes) */
    double set_zero, set_slope, cal_gain, cal_offset;
    double kp, ki, kd, kff, rate_limit, p_max;
    double filter_alpha;   /* Q8 */
    double min_pulse_ticks;
    double phase;          /* ticks: period start offset */
} BtChan;

typedef struct {
    int32_t nch, n_ticks, n_sub, supply_kind;      /* supply_kind 0 pump, 1 regulated */
    int32_t supply_fitted, exhaust_valves, period_ticks, pad;
    double p_atm, temp;
    /* supply tank and manifold */
    double v_tank, v_man, man_a, man_b;           /* tank -> manifold link dp = a m + b m|m| (mass flow) */
    /* pump: DC motor + diaphragm */
    double disp, eps, n_poly, load_frac;          /* m^3/rad, clearance ratio, compression index, torque share */
    double motor_r, motor_k, motor_j, motor_b, motor_tc;
    double v_batt, r_batt, batt_drain, batt_min;  /* V, ohm, V/s, V */
    double pump_duty, pump_idle, supply_on, supply_off;
    double sup_zero, sup_slope, sup_set_zero, sup_set_slope, sup_noise;
    /* regulator */
    double p_line, p_set, reg_area, reg_exh_area, reg_kx, reg_tau, reg_tau_valve;
    double t0;             /* s, time since power-on at tick 0 (sensor drift) */
    uint64_t seed;
    BtChan ch[BT_MAXCH];
} BtRig;

/* per tick: host command per channel (mode, value = duty or setpoint Pa) */
/* outputs per tick and channel: telemetry pressure, setpoint, duty logged commanded, duty latched,
   exhaust duty commanded, exhaust latched, mode, angle (rad), true sensed-node pressure (gauge) */
#define BT_NOUT 9
/* global outputs per tick: pump (0/1), supply telemetry (Pa), true tank gauge, true manifold gauge */
#define BT_NGOUT 4

#endif
