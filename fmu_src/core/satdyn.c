/*
 * satdyn: dynamics core of the combined system. See satdyn.h for the
 * conventions; the numpy reference is plant/newton_euler.py.
 *
 * Pure C11 + libm. No allocation, no global or static mutable state.
 */
#include "satdyn.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* ======================================================================
 * Small 3-vector / 3x3 algebra (row-major matrices)
 * ====================================================================== */

static inline void cross3(const double a[3], const double b[3], double out[3])
{
    const double x = a[1] * b[2] - a[2] * b[1];
    const double y = a[2] * b[0] - a[0] * b[2];
    const double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

static inline void matvec(const double M[9], const double v[3], double out[3])
{
    const double x = M[0] * v[0] + M[1] * v[1] + M[2] * v[2];
    const double y = M[3] * v[0] + M[4] * v[1] + M[5] * v[2];
    const double z = M[6] * v[0] + M[7] * v[1] + M[8] * v[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

static void matmul(const double A[9], const double B[9], double out[9])
{
    double C[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
    memcpy(out, C, sizeof C);
}

/* out = A B A^T */
static void congruence(const double A[9], const double B[9], double out[9])
{
    double AB[9];
    matmul(A, B, AB);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            out[3 * i + j] = AB[3 * i] * A[3 * j] + AB[3 * i + 1] * A[3 * j + 1] + AB[3 * i + 2] * A[3 * j + 2];
}

static void euler_xyz(const double e[3], double R[9])
{
    /* R = Rx(a) Ry(b) Rz(c) */
    const double ca = cos(e[0]), sa = sin(e[0]);
    const double cb = cos(e[1]), sb = sin(e[1]);
    const double cc = cos(e[2]), sc = sin(e[2]);
    const double Rx[9] = {1, 0, 0, 0, ca, -sa, 0, sa, ca};
    const double Ry[9] = {cb, 0, sb, 0, 1, 0, -sb, 0, cb};
    const double Rz[9] = {cc, -sc, 0, sc, cc, 0, 0, 0, 1};
    double T[9];
    matmul(Rx, Ry, T);
    matmul(T, Rz, R);
}

/* Eigenvalues of a symmetric 3x3 matrix, ascending (closed form, Smith 1961). */
static void sym_eigenvalues(const double A[9], double eig[3])
{
    const double p1 = A[1] * A[1] + A[2] * A[2] + A[5] * A[5];
    const double tr = A[0] + A[4] + A[8];
    const double q = tr / 3.0;
    const double d0 = A[0] - q, d1 = A[4] - q, d2 = A[8] - q;
    const double p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1;
    const double p = sqrt(p2 / 6.0);
    if (p == 0.0) {
        eig[0] = eig[1] = eig[2] = q;
        return;
    }
    const double B[9] = {d0 / p, A[1] / p, A[2] / p, A[3] / p, d1 / p, A[5] / p, A[6] / p, A[7] / p, d2 / p};
    const double detB = B[0] * (B[4] * B[8] - B[5] * B[7]) - B[1] * (B[3] * B[8] - B[5] * B[6])
                      + B[2] * (B[3] * B[7] - B[4] * B[6]);
    double r = 0.5 * detB;
    r = r < -1.0 ? -1.0 : (r > 1.0 ? 1.0 : r);
    const double phi = acos(r) / 3.0;
    const double two_pi_3 = 2.0943951023931954923;
    const double hi = q + 2.0 * p * cos(phi);
    const double lo = q + 2.0 * p * cos(phi + two_pi_3);
    eig[0] = lo;
    eig[1] = tr - hi - lo;
    eig[2] = hi;
}

/* ======================================================================
 * Parameter validation and model construction
 * ====================================================================== */

/* relative tolerance of the inertia checks, as plant/parameters.py INERTIA_RTOL */
#define SAT_INERTIA_RTOL 1e-9

typedef struct {
    char *msg;
    size_t len;
} msgbuf;

static int fail(msgbuf *mb, const char *fmt, ...)
{
    if (mb->msg != NULL && mb->len > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(mb->msg, mb->len, fmt, ap);
        va_end(ap);
        mb->msg[mb->len - 1] = '\0';
    }
    return 1;
}

static int check_finite(msgbuf *mb, const char *name, const double *v, int n)
{
    for (int i = 0; i < n; ++i)
        if (!isfinite(v[i])) {
            if (n == 1)
                return fail(mb, "%s = %g: must be finite", name, v[i]);
            return fail(mb, "%s[%d] = %g: must be finite", name, i, v[i]);
        }
    return 0;
}

static int check_inertia(msgbuf *mb, const char *name, const double I[9])
{
    double scale = 0.0, asym = 0.0;
    for (int i = 0; i < 9; ++i)
        scale = fmax(scale, fabs(I[i]));
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            asym = fmax(asym, fabs(I[3 * i + j] - I[3 * j + i]));
    if (scale == 0.0 || asym > SAT_INERTIA_RTOL * scale)
        return fail(mb, "%s = [%g %g %g; %g %g %g; %g %g %g]: inertia must be symmetric and non-zero", name,
                    I[0], I[1], I[2], I[3], I[4], I[5], I[6], I[7], I[8]);
    double eig[3];
    sym_eigenvalues(I, eig);
    if (!(eig[0] > 0.0))
        return fail(mb, "%s: inertia must be positive definite, eigenvalues %g %g %g", name, eig[0], eig[1], eig[2]);
    if (eig[2] > (eig[0] + eig[1]) * (1.0 + SAT_INERTIA_RTOL))
        return fail(mb, "%s: principal moments %g %g %g break the triangle inequality (%g > %g + %g)", name,
                    eig[0], eig[1], eig[2], eig[2], eig[0], eig[1]);
    return 0;
}

static int check_body(msgbuf *mb, const char *name, const sat_body *b, int check_com)
{
    char field[96];
    snprintf(field, sizeof field, "%s.mass", name);
    if (check_finite(mb, field, &b->mass, 1))
        return 1;
    if (!(b->mass > 0.0))
        return fail(mb, "%s = %g: must be > 0", field, b->mass);
    if (check_com) {
        snprintf(field, sizeof field, "%s.com", name);
        if (check_finite(mb, field, b->com, 3))
            return 1;
    }
    snprintf(field, sizeof field, "%s.inertia", name);
    if (check_finite(mb, field, b->inertia, 9))
        return 1;
    return check_inertia(mb, field, b->inertia);
}

static int check_dh(msgbuf *mb, const char *name, const sat_dh *r)
{
    char field[96];
    const double *v[4] = {&r->a, &r->alpha, &r->d, &r->theta_offset};
    const char *n[4] = {"a", "alpha", "d", "theta_offset"};
    for (int i = 0; i < 4; ++i) {
        snprintf(field, sizeof field, "%s.%s", name, n[i]);
        if (check_finite(mb, field, v[i], 1))
            return 1;
    }
    return 0;
}

static int validate(msgbuf *mb, const sat_params *p)
{
    char name[64];
    if (check_body(mb, "base", &p->base, 0))
        return 1;
    if (check_finite(mb, "arm_a_mount_position", p->arm_a_mount_position, 3) ||
        check_finite(mb, "arm_a_mount_euler_xyz", p->arm_a_mount_euler_xyz, 3))
        return 1;
    for (int i = 0; i < SAT_NA; ++i) {
        snprintf(name, sizeof name, "arm_a_dh[%d]", i);
        if (check_dh(mb, name, &p->arm_a_dh[i]))
            return 1;
        snprintf(name, sizeof name, "arm_a_link[%d]", i);
        if (check_body(mb, name, &p->arm_a_link[i], 1))
            return 1;
    }
    if (check_finite(mb, "arm_b_mount_position", p->arm_b_mount_position, 3) ||
        check_finite(mb, "arm_b_mount_euler_xyz", p->arm_b_mount_euler_xyz, 3) ||
        check_dh(mb, "arm_b_pitch_row", &p->arm_b_pitch_row) ||
        check_dh(mb, "arm_b_yaw_row", &p->arm_b_yaw_row) ||
        check_body(mb, "arm_b_cross", &p->arm_b_cross, 1) ||
        check_body(mb, "arm_b_link", &p->arm_b_link, 1) ||
        check_body(mb, "arm_b_camera", &p->arm_b_camera, 1) ||
        check_finite(mb, "monitoring_point", p->monitoring_point, 3) ||
        check_body(mb, "target", &p->target, 0) ||
        check_finite(mb, "target_centroid_in_frame7", p->target_centroid_in_frame7, 3) ||
        check_finite(mb, "target_euler_xyz_in_frame7", p->target_euler_xyz_in_frame7, 3))
        return 1;
    return 0;
}

static void set_rigid(sat_rigid *out, double mass, const double com[3], const double inertia[9])
{
    out->mass = mass;
    for (int i = 0; i < 3; ++i) {
        out->com[i] = com[i];
        out->mcom[i] = mass * com[i];
    }
    for (int i = 0; i < 3; ++i)       /* exactly symmetric */
        for (int j = 0; j < 3; ++j)
            out->inertia[3 * i + j] = 0.5 * (inertia[3 * i + j] + inertia[3 * j + i]);
}

/* Parallel-axis term m (|d|^2 E - d d^T), added to I. */
static void add_shift(double I[9], double m, const double d[3])
{
    const double dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            I[3 * i + j] += m * ((i == j ? dd : 0.0) - d[i] * d[j]);
}

/* Lump body 2 (frame at p12, rotation R12 in body 1's frame) into body 1: paper Eq. 18-19. */
static void merge(sat_rigid *out, const sat_body *b1, const sat_body *b2, const double R12[9], const double p12[3])
{
    const double m = b1->mass + b2->mass;
    double c2[3], c[3], d1[3], d2[3], I[9];
    matvec(R12, b2->com, c2);
    for (int i = 0; i < 3; ++i) {
        c2[i] += p12[i];
        c[i] = (b1->mass * b1->com[i] + b2->mass * c2[i]) / m;      /* Eq. 18 */
        d1[i] = b1->com[i] - c[i];
        d2[i] = c2[i] - c[i];
    }
    congruence(R12, b2->inertia, I);
    for (int i = 0; i < 9; ++i)
        I[i] += b1->inertia[i];
    add_shift(I, b1->mass, d1);                                     /* Eq. 19 */
    add_shift(I, b2->mass, d2);
    set_rigid(out, m, c, I);
}

static void set_row(sat_row *out, const sat_dh *dh)
{
    out->a = dh->a;
    out->d = dh->d;
    out->cos_alpha = cos(dh->alpha);
    out->sin_alpha = sin(dh->alpha);
    out->theta_offset = dh->theta_offset;
}

SATDYN_API size_t sat_model_size(void) { return sizeof(sat_model); }
SATDYN_API size_t sat_data_size(void) { return sizeof(sat_data); }
SATDYN_API size_t sat_params_size(void) { return sizeof(sat_params); }

SATDYN_API int sat_model_init(sat_model *model, const sat_params *p, char *msg, size_t msg_len)
{
    msgbuf mb = {msg, msg_len};
    if (msg != NULL && msg_len > 0)
        msg[0] = '\0';
    if (model == NULL || p == NULL)
        return fail(&mb, "sat_model_init: model and params must not be NULL");
    if (validate(&mb, p))
        return 1;

    memset(model, 0, sizeof *model);
    const double zero[3] = {0.0, 0.0, 0.0};
    const double eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};

    set_rigid(&model->base, p->base.mass, zero, p->base.inertia);

    euler_xyz(p->arm_a_mount_euler_xyz, model->arm_a_mount_R);
    memcpy(model->arm_a_mount_p, p->arm_a_mount_position, sizeof model->arm_a_mount_p);
    euler_xyz(p->target_euler_xyz_in_frame7, model->target_R7);
    memcpy(model->target_p7, p->target_centroid_in_frame7, sizeof model->target_p7);
    for (int i = 0; i < SAT_NA; ++i) {
        set_row(&model->arm_a_row[i], &p->arm_a_dh[i]);
        if (i < SAT_NA - 1) {
            set_rigid(&model->arm_a_body[i], p->arm_a_link[i].mass, p->arm_a_link[i].com, p->arm_a_link[i].inertia);
        } else {
            sat_body target = p->target;
            memset(target.com, 0, sizeof target.com);   /* the target frame is at its centroid */
            merge(&model->arm_a_body[i], &p->arm_a_link[i], &target, model->target_R7, model->target_p7);
        }
    }

    euler_xyz(p->arm_b_mount_euler_xyz, model->arm_b_mount_R);
    memcpy(model->arm_b_mount_p, p->arm_b_mount_position, sizeof model->arm_b_mount_p);
    set_row(&model->arm_b_pitch, &p->arm_b_pitch_row);
    set_row(&model->arm_b_yaw, &p->arm_b_yaw_row);
    set_rigid(&model->arm_b_cross, p->arm_b_cross.mass, p->arm_b_cross.com, p->arm_b_cross.inertia);
    set_rigid(&model->arm_b_link, p->arm_b_link.mass, p->arm_b_link.com, p->arm_b_link.inertia);
    merge(&model->arm_b_last, &p->arm_b_link, &p->arm_b_camera, eye, zero);
    memcpy(model->monitoring_point, p->monitoring_point, sizeof model->monitoring_point);

    double total = model->base.mass;
    for (int i = 0; i < SAT_NA; ++i)
        total += model->arm_a_body[i].mass;
    total += SAT_NB_SEG * SAT_NB_UJ * (model->arm_b_cross.mass + model->arm_b_link.mass)
           - model->arm_b_link.mass + model->arm_b_last.mass;
    model->total_mass = total;
    return 0;
}

SATDYN_API double sat_model_total_mass(const sat_model *model) { return model->total_mass; }

/* ======================================================================
 * The recursion over the rows of both chains (paper §3)
 *
 * Only the base is free; the joints are prescribed. A single outward sweep
 * gives every body's CoM acceleration, angular velocity and acceleration;
 * the wrench the arms exert on the base is minus the sum of the bodies'
 * inertial wrenches (Newton m a_c, Euler I wd + w x I w), moments about the
 * base CoM: the same as the inward force recursion's base wrench, without
 * the joint torques nobody needs here.
 * All vectors inertial; positions s relative to the base CoM.
 * ====================================================================== */

typedef struct {
    double R[9];   /* frame rotation (frame -> inertial) */
    double s[3];   /* frame origin relative to the base CoM */
    double v[3];   /* origin velocity */
    double a[3];   /* origin acceleration */
    double w[3];   /* angular velocity of the body carrying the frame */
    double wd[3];  /* its angular acceleration */
} frame;

enum { SWEEP_VEL = 1, SWEEP_ACC = 2, SWEEP_INERTIA = 4 };

typedef struct {
    double mass, first[3];     /* sum m, sum m s_c */
    double J[9];               /* sum I_c + m (|s_c|^2 E - s_c s_c^T): rotational inertia about the base CoM */
    double F[3], T[3];         /* sum of inertial wrenches m a_c, s_c x m a_c + I wd + w x I w */
    double P[3], L[3];         /* sum m v_c, sum s_c x m v_c + I w (about the base CoM) */
} sums;

static void chain_start(frame *f, const sat_base *b, const double acc[6], const double mount_R[9],
                        const double mount_p[3], int flags)
{
    double t[3];
    matmul(b->R, mount_R, f->R);
    matvec(b->R, mount_p, f->s);
    memset(f->v, 0, sizeof f->v);
    memset(f->a, 0, sizeof f->a);
    memset(f->w, 0, sizeof f->w);
    memset(f->wd, 0, sizeof f->wd);
    if (flags & (SWEEP_VEL | SWEEP_ACC)) {
        cross3(b->w, f->s, t);
        for (int i = 0; i < 3; ++i) {
            f->v[i] = b->v[i] + t[i];
            f->w[i] = b->w[i];
        }
    }
    if (flags & SWEEP_ACC) {
        double u[3];
        cross3(b->w, t, u);
        for (int i = 0; i < 3; ++i)
            f->a[i] = u[i];
        if (acc != NULL) {
            cross3(acc + 3, f->s, t);
            for (int i = 0; i < 3; ++i) {
                f->a[i] += acc[i] + t[i];
                f->wd[i] = acc[3 + i];
            }
        }
    }
}

/* Advance through one revolute D-H row: joint about z of the current frame. */
static void row_advance(frame *f, const sat_row *row, double q, double qd, double qdd, int flags)
{
    const double th = q + row->theta_offset;
    const double ct = cos(th), st = sin(th);
    const double ca = row->cos_alpha, sa = row->sin_alpha;
    const double k[3] = {f->R[2], f->R[5], f->R[8]};
    double R[9], d[3];
    for (int i = 0; i < 3; ++i) {
        const double x = f->R[3 * i], y = f->R[3 * i + 1], z = f->R[3 * i + 2];
        const double u = -st * x + ct * y;
        R[3 * i] = ct * x + st * y;
        R[3 * i + 1] = ca * u + sa * z;
        R[3 * i + 2] = -sa * u + ca * z;
        d[i] = row->a * R[3 * i] + row->d * z;     /* O_{i-1} -> O_i = R_{i-1} [a c, a s, d] */
    }
    if (flags & (SWEEP_VEL | SWEEP_ACC)) {
        double kqd[3], t[3];
        for (int i = 0; i < 3; ++i)
            kqd[i] = k[i] * qd;
        if (flags & SWEEP_ACC) {
            cross3(f->w, kqd, t);
            for (int i = 0; i < 3; ++i)
                f->wd[i] += k[i] * qdd + t[i];
        }
        for (int i = 0; i < 3; ++i)
            f->w[i] += kqd[i];
        cross3(f->w, d, t);
        if (flags & SWEEP_ACC) {
            double u[3], e[3];
            cross3(f->wd, d, u);
            cross3(f->w, t, e);
            for (int i = 0; i < 3; ++i)
                f->a[i] += u[i] + e[i];
        }
        for (int i = 0; i < 3; ++i)
            f->v[i] += t[i];
    }
    memcpy(f->R, R, sizeof R);
    for (int i = 0; i < 3; ++i)
        f->s[i] += d[i];
}

/* Add the body carried by the current frame to the sums. */
static void body_accumulate(sums *S, const frame *f, const sat_rigid *b, int flags)
{
    double c[3], sc[3];
    matvec(f->R, b->com, c);
    for (int i = 0; i < 3; ++i)
        sc[i] = f->s[i] + c[i];
    S->mass += b->mass;
    for (int i = 0; i < 3; ++i)
        S->first[i] += b->mass * sc[i];
    if (!(flags & (SWEEP_VEL | SWEEP_ACC | SWEEP_INERTIA)))
        return;
    double I[9];
    congruence(f->R, b->inertia, I);
    if (flags & SWEEP_INERTIA) {
        for (int i = 0; i < 9; ++i)
            S->J[i] += I[i];
        add_shift(S->J, b->mass, sc);
    }
    double t[3], Iw[3];
    matvec(I, f->w, Iw);
    cross3(f->w, c, t);
    if (flags & SWEEP_VEL) {
        double vc[3], u[3];
        for (int i = 0; i < 3; ++i)
            vc[i] = b->mass * (f->v[i] + t[i]);
        cross3(sc, vc, u);
        for (int i = 0; i < 3; ++i) {
            S->P[i] += vc[i];
            S->L[i] += u[i] + Iw[i];
        }
    }
    if (flags & SWEEP_ACC) {
        double u[3], e[3], Fm[3], n[3], g[3], Iwd[3];
        cross3(f->wd, c, u);
        cross3(f->w, t, e);
        for (int i = 0; i < 3; ++i)
            Fm[i] = b->mass * (f->a[i] + u[i] + e[i]);                 /* Newton */
        cross3(sc, Fm, n);
        matvec(I, f->wd, Iwd);
        cross3(f->w, Iw, g);
        for (int i = 0; i < 3; ++i) {
            S->F[i] += Fm[i];
            S->T[i] += n[i] + Iwd[i] + g[i];                           /* Euler, moment about the base CoM */
        }
    }
}

static void sweep(const sat_model *m, const sat_base *b, const double acc[6], const double q[SAT_NQ],
                  const double qd[SAT_NQ], const double qdd[SAT_NQ], int flags, sums *S)
{
    static const double zeros[SAT_NQ] = {0};
    frame f;
    memset(S, 0, sizeof *S);
    if (qd == NULL)
        qd = zeros;
    if (qdd == NULL)
        qdd = zeros;

    chain_start(&f, b, acc, m->arm_a_mount_R, m->arm_a_mount_p, flags);
    for (int i = 0; i < SAT_NA; ++i) {
        row_advance(&f, &m->arm_a_row[i], q[i], qd[i], qdd[i], flags);
        body_accumulate(S, &f, &m->arm_a_body[i], flags);
    }

    chain_start(&f, b, acc, m->arm_b_mount_R, m->arm_b_mount_p, flags);
    for (int s = 0; s < SAT_NB_SEG; ++s) {
        const int jp = SAT_NA + 2 * s, jy = jp + 1;
        for (int u = 0; u < SAT_NB_UJ; ++u) {
            const int last = (s == SAT_NB_SEG - 1) && (u == SAT_NB_UJ - 1);
            row_advance(&f, &m->arm_b_pitch, q[jp], qd[jp], qdd[jp], flags);
            body_accumulate(S, &f, &m->arm_b_cross, flags);
            row_advance(&f, &m->arm_b_yaw, q[jy], qd[jy], qdd[jy], flags);
            body_accumulate(S, &f, last ? &m->arm_b_last : &m->arm_b_link, flags);
        }
    }
}

/* H of a body set about the base CoM: [[m E, -[h]], [[h], J]] */
static void spatial_from_sums(double mass, const double h[3], const double J[9], double H[36])
{
    memset(H, 0, 36 * sizeof(double));
    for (int i = 0; i < 3; ++i) {
        H[6 * i + i] = mass;
        for (int j = 0; j < 3; ++j)
            H[6 * (3 + i) + 3 + j] = J[3 * i + j];
    }
    /* [h] = [[0, -h2, h1], [h2, 0, -h0], [-h1, h0, 0]] in the lower-left block, minus it upper-right */
    const double S[9] = {0, -h[2], h[1], h[2], 0, -h[0], -h[1], h[0], 0};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            H[6 * (3 + i) + j] = S[3 * i + j];
            H[6 * i + 3 + j] = -S[3 * i + j];
        }
}

static void base_rot_inertia(const sat_model *m, const sat_base *b, double J[9])
{
    congruence(b->R, m->base.inertia, J);
}

/* ======================================================================
 * Public API
 * ====================================================================== */

SATDYN_API void sat_forward_dynamics(const sat_model *model, sat_data *data, const sat_base *base,
                                     const double q[SAT_NQ], const double qd[SAT_NQ], const double qdd[SAT_NQ],
                                     const double wrench_ext[6], const double h_wheels[3], double acc[6])
{
    sums S;
    sweep(model, base, NULL, q, qd, qdd, SWEEP_ACC | SWEEP_INERTIA, &S);

    /* reaction at zero base acceleration, and the arms' composite inertia */
    for (int i = 0; i < 3; ++i) {
        data->reaction0[i] = -S.F[i];
        data->reaction0[3 + i] = -S.T[i];
    }
    spatial_from_sums(S.mass, S.first, S.J, data->H_arms);

    /* whole system: add the base (CoM at the reference point) */
    double Jb[9], Jsys[9];
    base_rot_inertia(model, base, Jb);
    for (int i = 0; i < 9; ++i)
        Jsys[i] = S.J[i] + Jb[i];
    const double M = S.mass + model->base.mass;
    spatial_from_sums(M, S.first, Jsys, data->H);

    /* bias wrench b: base balance residual at zero acceleration (plant/newton_euler.py):
     * b = [0; w x J_b w + w x R h_w] - reaction0;   H acc = W_ext - b */
    double Jw[3], hw[3] = {0, 0, 0}, g[3];
    matvec(Jb, base->w, Jw);
    if (h_wheels != NULL) {
        double hb[3];
        matvec(base->R, h_wheels, hb);
        for (int i = 0; i < 3; ++i)
            hw[i] = hb[i];
    }
    for (int i = 0; i < 3; ++i)
        Jw[i] += hw[i];
    cross3(base->w, Jw, g);
    double rhs[6];
    for (int i = 0; i < 3; ++i) {
        rhs[i] = (wrench_ext ? wrench_ext[i] : 0.0) + data->reaction0[i];
        rhs[3 + i] = (wrench_ext ? wrench_ext[3 + i] : 0.0) + data->reaction0[3 + i] - g[i];
    }

    /* solve [[M E, -[h]], [[h], J]] [a; alpha] = [F; T] by the Schur complement:
     * a = (F + h x alpha) / M;  (J + [h][h] / M) alpha = T - h x F / M  (J about the system CoM, SPD) */
    const double *h = S.first;
    double hF[3], Jc[9], t[3];
    cross3(h, rhs, hF);
    for (int i = 0; i < 3; ++i)
        t[i] = rhs[3 + i] - hF[i] / M;
    const double hh = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            Jc[3 * i + j] = Jsys[3 * i + j] + (h[i] * h[j] - (i == j ? hh : 0.0)) / M;
    /* Cholesky of the 3x3 SPD Jc */
    const double l00 = sqrt(Jc[0]);
    const double l10 = Jc[3] / l00, l20 = Jc[6] / l00;
    const double l11 = sqrt(Jc[4] - l10 * l10);
    const double l21 = (Jc[7] - l20 * l10) / l11;
    const double l22 = sqrt(Jc[8] - l20 * l20 - l21 * l21);
    const double y0 = t[0] / l00;
    const double y1 = (t[1] - l10 * y0) / l11;
    const double y2 = (t[2] - l20 * y0 - l21 * y1) / l22;
    double alpha[3];
    alpha[2] = y2 / l22;
    alpha[1] = (y1 - l21 * alpha[2]) / l11;
    alpha[0] = (y0 - l10 * alpha[1] - l20 * alpha[2]) / l00;
    double ha[3];
    cross3(h, alpha, ha);
    for (int i = 0; i < 3; ++i) {
        acc[i] = (rhs[i] + ha[i]) / M;
        acc[3 + i] = alpha[i];
    }

    /* the reaction is affine in the base acceleration: W(acc) = W(0) - H_arms acc */
    for (int i = 0; i < 6; ++i) {
        double r = data->reaction0[i];
        for (int j = 0; j < 6; ++j)
            r -= data->H_arms[6 * i + j] * acc[j];
        data->reaction[i] = r;
    }
}

SATDYN_API void sat_reaction_wrench(const sat_model *model, sat_data *data, const sat_base *base, const double acc[6],
                                    const double q[SAT_NQ], const double qd[SAT_NQ], const double qdd[SAT_NQ],
                                    double wrench[6])
{
    sums S;
    (void)data;
    sweep(model, base, acc, q, qd, qdd, SWEEP_ACC, &S);
    for (int i = 0; i < 3; ++i) {
        wrench[i] = -S.F[i];
        wrench[3 + i] = -S.T[i];
    }
}

SATDYN_API void sat_composite_inertia(const sat_model *model, sat_data *data, const sat_base *base,
                                      const double q[SAT_NQ], double H[36])
{
    sums S;
    double Jb[9];
    (void)data;
    sweep(model, base, NULL, q, NULL, NULL, SWEEP_INERTIA, &S);
    base_rot_inertia(model, base, Jb);
    for (int i = 0; i < 9; ++i)
        S.J[i] += Jb[i];
    spatial_from_sums(S.mass + model->base.mass, S.first, S.J, H);
}

SATDYN_API const double *sat_data_reaction(const sat_data *data) { return data->reaction; }
SATDYN_API const double *sat_data_H(const sat_data *data) { return data->H; }

SATDYN_API void sat_momentum(const sat_model *model, sat_data *data, const sat_base *base,
                             const double q[SAT_NQ], const double qd[SAT_NQ], const double h_wheels[3],
                             double P[3], double L[3])
{
    sums S;
    double Jb[9], Jw[3], u[3];
    (void)data;
    sweep(model, base, NULL, q, qd, NULL, SWEEP_VEL, &S);
    base_rot_inertia(model, base, Jb);
    matvec(Jb, base->w, Jw);
    for (int i = 0; i < 3; ++i) {
        P[i] = S.P[i] + model->base.mass * base->v[i];
        L[i] = S.L[i] + Jw[i];        /* about the base CoM so far */
    }
    if (h_wheels != NULL) {
        double hb[3];
        matvec(base->R, h_wheels, hb);
        for (int i = 0; i < 3; ++i)
            L[i] += hb[i];
    }
    /* about the inertial origin: L_O = L_rb + r_b x P */
    cross3(base->r, P, u);
    for (int i = 0; i < 3; ++i)
        L[i] += u[i];
}

SATDYN_API void sat_center_of_mass(const sat_model *model, sat_data *data, const sat_base *base,
                                   const double q[SAT_NQ], double com[3])
{
    sums S;
    (void)data;
    sweep(model, base, NULL, q, NULL, NULL, 0, &S);
    const double M = S.mass + model->base.mass;
    for (int i = 0; i < 3; ++i)
        com[i] = base->r[i] + S.first[i] / M;
}

/* Frames of Arm-a; optional Jacobian. Returns {7}. */
SATDYN_API void sat_arm_a_tip(const sat_model *model, sat_data *data, const sat_base *base,
                              const double q[SAT_NQ], double p[3], double R[9], double J[6 * SAT_NA])
{
    frame f;
    double ax[SAT_NA][3], org[SAT_NA][3];
    (void)data;
    chain_start(&f, base, NULL, model->arm_a_mount_R, model->arm_a_mount_p, 0);
    for (int i = 0; i < SAT_NA; ++i) {
        ax[i][0] = f.R[2];
        ax[i][1] = f.R[5];
        ax[i][2] = f.R[8];
        memcpy(org[i], f.s, sizeof org[i]);
        row_advance(&f, &model->arm_a_row[i], q[i], 0.0, 0.0, 0);
    }
    for (int i = 0; i < 3; ++i)
        p[i] = base->r[i] + f.s[i];
    memcpy(R, f.R, sizeof f.R);
    if (J != NULL) {
        for (int c = 0; c < SAT_NA; ++c) {
            double d[3], t[3];
            for (int i = 0; i < 3; ++i)
                d[i] = f.s[i] - org[c][i];
            cross3(ax[c], d, t);
            for (int i = 0; i < 3; ++i) {
                J[SAT_NA * i + c] = t[i];
                J[SAT_NA * (3 + i) + c] = ax[c][i];
            }
        }
    }
}

SATDYN_API void sat_arm_b_monitoring(const sat_model *model, sat_data *data, const sat_base *base,
                                     const double q[SAT_NQ], double p[3], double R[9], double J[6 * SAT_NB])
{
    frame f;
    /* per active column: sum of axes k and of k x s (s = row origin); J_lin = (sum k) x P - sum k x s */
    double ksum[SAT_NB][3], kxs[SAT_NB][3];
    (void)data;
    memset(ksum, 0, sizeof ksum);
    memset(kxs, 0, sizeof kxs);
    chain_start(&f, base, NULL, model->arm_b_mount_R, model->arm_b_mount_p, 0);
    for (int s = 0; s < SAT_NB_SEG; ++s) {
        for (int u = 0; u < SAT_NB_UJ; ++u) {
            for (int r = 0; r < 2; ++r) {
                const int c = 2 * s + r;
                const double k[3] = {f.R[2], f.R[5], f.R[8]};
                double t[3];
                cross3(k, f.s, t);
                for (int i = 0; i < 3; ++i) {
                    ksum[c][i] += k[i];
                    kxs[c][i] += t[i];
                }
                row_advance(&f, r ? &model->arm_b_yaw : &model->arm_b_pitch, q[SAT_NA + c], 0.0, 0.0, 0);
            }
        }
    }
    double mp[3], P[3];
    matvec(f.R, model->monitoring_point, mp);
    for (int i = 0; i < 3; ++i) {
        P[i] = f.s[i] + mp[i];
        p[i] = base->r[i] + P[i];
    }
    memcpy(R, f.R, sizeof f.R);
    if (J != NULL) {
        for (int c = 0; c < SAT_NB; ++c) {
            double t[3];
            cross3(ksum[c], P, t);
            for (int i = 0; i < 3; ++i) {
                J[SAT_NB * i + c] = t[i] - kxs[c][i];
                J[SAT_NB * (3 + i) + c] = ksum[c][i];
            }
        }
    }
}

SATDYN_API void sat_target_pose(const sat_model *model, sat_data *data, const sat_base *base,
                                const double q[SAT_NQ], double p[3], double R[9])
{
    double p7[3], R7[9], t[3];
    sat_arm_a_tip(model, data, base, q, p7, R7, NULL);
    matvec(R7, model->target_p7, t);
    for (int i = 0; i < 3; ++i)
        p[i] = p7[i] + t[i];
    matmul(R7, model->target_R7, R);
}
