/*
 * ctl_law.h: the pieces of the base-stabilisation law both controller cores use, the reference
 * robot's (satctl.c) and any tree robot's (treectl.c): the quintic time law (paper Eq. 16-17),
 * the feedforward limiter (Eq. 30) and the FF+PD law (Eq. 21-22) on constant gain matrices
 * (docs/reference-model.md §8). Header-only, static inline, C11 + libm.
 */
#ifndef SATFMU_CTL_LAW_H
#define SATFMU_CTL_LAW_H

#include <math.h>

/* s(tau), ds/dtau, d2s/dtau2 of the quintic s = 10 tau^3 - 15 tau^4 + 6 tau^5, clamped outside [0, 1]. */
static inline void ctl_quintic(double tau, double s[3])
{
    if (tau <= 0.0) {
        s[0] = s[1] = s[2] = 0.0;
        return;
    }
    if (tau >= 1.0) {
        s[0] = 1.0;
        s[1] = s[2] = 0.0;
        return;
    }
    /* (1 - tau)^2 by pow, as Python's `** 2` (glibc's pow is not always x * x, and the compiler
     * would turn pow(x, 2.0) with a literal 2.0 into x * x) */
    volatile double two = 2.0;
    const double t2 = tau * tau;
    s[0] = t2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau));   /* Eq. 16 */
    s[1] = 30.0 * t2 * pow(1.0 - tau, two);                /* Eq. 17 */
    s[2] = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau);
}

/* Eq. 30: each component of ff[6] clipped to +-limit[i] (a NaN passes, as numpy's clip). */
static inline void ctl_limit(const double ff[6], const double limit[6], double out[6])
{
    for (int i = 0; i < 6; ++i) {
        const double lo = -limit[i], hi = limit[i];
        const double v = ff[i] < lo ? lo : ff[i];
        out[i] = v > hi ? hi : v;
    }
}

/* Eq. 21-22: u = -(G_e e + G_de de + ff_limited) with errors = [e_p; e_o; de_p; de_o]. */
static inline void ctl_law(const double gain_e[6][6], const double gain_de[6][6], const double errors[12],
                           const double ff_limited[6], double u[6])
{
    for (int i = 0; i < 6; ++i) {
        double s = 0.0;
        for (int j = 0; j < 6; ++j)
            s += gain_e[i][j] * errors[j];
        for (int j = 0; j < 6; ++j)
            s += gain_de[i][j] * errors[6 + j];
        u[i] = -(s + ff_limited[i]);
    }
}

#endif
