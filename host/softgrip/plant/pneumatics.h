/* Pneumatic helpers shared by the plant kernel (kernel.c) and the diagnosis's truth kernel
 * (diagnosis/synth/truth_kernel.c): both use the same nominal ISO 6358 valve law and angle table. */
#ifndef SOFTGRIP_PNEUMATICS_H
#define SOFTGRIP_PNEUMATICS_H
#include <math.h>

#include "plant_layout.h"

/* ISO 6358 mass flow (kg/s) from absolute pressure pu to pd, signed, with a linear laminar end zone. */
static double iso_flow(double c, double b, double pu, double pd, double rho_anr, double r_lam) {
    double sign = 1.0, r, phi;
    if (c <= 0.0) return 0.0;
    if (pd > pu) { double t = pu; pu = pd; pd = t; sign = -1.0; }
    if (pu <= 0.0) return 0.0;
    r = pd / pu;
    if (r <= b) phi = 1.0;
    else if (r < r_lam) { double q = (r - b) / (1.0 - b); phi = sqrt(1.0 - q * q); }
    else { double q = (r_lam - b) / (1.0 - b); phi = sqrt(1.0 - q * q) * (1.0 - r) / (1.0 - r_lam); }
    return sign * c * pu * rho_anr * phi;
}

/* Quasi-static angle (rad) at gauge pressure pg from the odd-symmetric table. */
static double table_angle(const double *tab, double dp, double pg) {
    double s = pg < 0.0 ? -1.0 : 1.0, x = fabs(pg) / dp;
    int i;
    if (x != x) x = 0.0;                                /* not a number: never index out of bounds */
    i = x < TABLE_N - 1 ? (int)x : TABLE_N - 2;         /* beyond the table: its last segment, extrapolated */
    return s * (tab[i] + (tab[i + 1] - tab[i]) * (x - i));
}

#endif
