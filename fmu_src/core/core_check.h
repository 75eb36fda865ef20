/*
 * core_check.h: the parameter checks the C dynamics cores share (satdyn_model.c,
 * sattree_model.c): finite numbers, a rigid body's mass, CoM and inertia (the rules
 * of plant/parameters.py). Each failed check writes its message with core_fail
 * (core_msg.h) and returns 1. Header-only (static inline), for the same builds as
 * spatial.h.
 */
#ifndef SATFMU_CORE_CHECK_H
#define SATFMU_CORE_CHECK_H

#include <math.h>
#include <stdio.h>

#include "core_msg.h"
#include "spatial.h"

/* relative tolerance of the inertia checks, as plant/parameters.py INERTIA_RTOL */
#define CORE_INERTIA_RTOL 1e-9

/* every v[0..n-1] finite; the message names name (and the element when n > 1) */
static inline int core_check_finite(core_msgbuf *mb, const char *name, const double *v, int n)
{
    for (int i = 0; i < n; ++i)
        if (!isfinite(v[i])) {
            if (n == 1)
                return core_fail(mb, "%s = %g: must be finite", name, v[i]);
            return core_fail(mb, "%s[%d] = %g: must be finite", name, i, v[i]);
        }
    return 0;
}

/* I symmetric, non-zero, positive definite, principal moments obeying the triangle inequality */
static inline int core_check_inertia(core_msgbuf *mb, const char *name, const double I[9])
{
    double scale = 0.0, asym = 0.0;
    for (int i = 0; i < 9; ++i)
        scale = fmax(scale, fabs(I[i]));
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            asym = fmax(asym, fabs(I[3 * i + j] - I[3 * j + i]));
    if (scale == 0.0 || asym > CORE_INERTIA_RTOL * scale)
        return core_fail(mb, "%s = [%g %g %g; %g %g %g; %g %g %g]: inertia must be symmetric and non-zero", name,
                    I[0], I[1], I[2], I[3], I[4], I[5], I[6], I[7], I[8]);
    double eig[3];
    sp_sym_eigenvalues(I, eig);
    if (!(eig[0] > 0.0))
        return core_fail(mb, "%s: inertia must be positive definite, eigenvalues %g %g %g", name, eig[0], eig[1], eig[2]);
    if (eig[2] > (eig[0] + eig[1]) * (1.0 + CORE_INERTIA_RTOL))
        return core_fail(mb, "%s: principal moments %g %g %g break the triangle inequality (%g > %g + %g)", name,
                    eig[0], eig[1], eig[2], eig[2], eig[0], eig[1]);
    return 0;
}

/* A rigid body named name: mass finite and > 0, com finite (com NULL: not checked), inertia
 * (about the CoM) finite and physical; the messages name name.mass, name.com, name.inertia. */
static inline int core_check_body(core_msgbuf *mb, const char *name, double mass, const double *com,
                                  const double inertia[9])
{
    char field[112];
    snprintf(field, sizeof field, "%s.mass", name);
    if (core_check_finite(mb, field, &mass, 1))
        return 1;
    if (!(mass > 0.0))
        return core_fail(mb, "%s = %g: must be > 0", field, mass);
    if (com != NULL) {
        snprintf(field, sizeof field, "%s.com", name);
        if (core_check_finite(mb, field, com, 3))
            return 1;
    }
    snprintf(field, sizeof field, "%s.inertia", name);
    if (core_check_finite(mb, field, inertia, 9))
        return 1;
    return core_check_inertia(mb, field, inertia);
}

#endif
