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

/* out = A B (straight-line: the compiler keeps everything in registers) */
static inline void matmul(const double A[9], const double B[9], double out[9])
{
    const double c0 = A[0] * B[0] + A[1] * B[3] + A[2] * B[6];
    const double c1 = A[0] * B[1] + A[1] * B[4] + A[2] * B[7];
    const double c2 = A[0] * B[2] + A[1] * B[5] + A[2] * B[8];
    const double c3 = A[3] * B[0] + A[4] * B[3] + A[5] * B[6];
    const double c4 = A[3] * B[1] + A[4] * B[4] + A[5] * B[7];
    const double c5 = A[3] * B[2] + A[4] * B[5] + A[5] * B[8];
    const double c6 = A[6] * B[0] + A[7] * B[3] + A[8] * B[6];
    const double c7 = A[6] * B[1] + A[7] * B[4] + A[8] * B[7];
    const double c8 = A[6] * B[2] + A[7] * B[5] + A[8] * B[8];
    out[0] = c0; out[1] = c1; out[2] = c2;
    out[3] = c3; out[4] = c4; out[5] = c5;
    out[6] = c6; out[7] = c7; out[8] = c8;
}

/* out = A S A^T for a symmetric S (only its upper triangle is read); out is exactly symmetric. */
static inline void congruence(const double A[9], const double S[9], double out[9])
{
    const double s00 = S[0], s01 = S[1], s02 = S[2], s11 = S[4], s12 = S[5], s22 = S[8];
    /* B = A S */
    const double b00 = A[0] * s00 + A[1] * s01 + A[2] * s02;
    const double b01 = A[0] * s01 + A[1] * s11 + A[2] * s12;
    const double b02 = A[0] * s02 + A[1] * s12 + A[2] * s22;
    const double b10 = A[3] * s00 + A[4] * s01 + A[5] * s02;
    const double b11 = A[3] * s01 + A[4] * s11 + A[5] * s12;
    const double b12 = A[3] * s02 + A[4] * s12 + A[5] * s22;
    const double b20 = A[6] * s00 + A[7] * s01 + A[8] * s02;
    const double b21 = A[6] * s01 + A[7] * s11 + A[8] * s12;
    const double b22 = A[6] * s02 + A[7] * s12 + A[8] * s22;
    /* B A^T, upper triangle */
    const double o00 = b00 * A[0] + b01 * A[1] + b02 * A[2];
    const double o01 = b00 * A[3] + b01 * A[4] + b02 * A[5];
    const double o02 = b00 * A[6] + b01 * A[7] + b02 * A[8];
    const double o11 = b10 * A[3] + b11 * A[4] + b12 * A[5];
    const double o12 = b10 * A[6] + b11 * A[7] + b12 * A[8];
    const double o22 = b20 * A[6] + b21 * A[7] + b22 * A[8];
    out[0] = o00; out[1] = o01; out[2] = o02;
    out[3] = o01; out[4] = o11; out[5] = o12;
    out[6] = o02; out[7] = o12; out[8] = o22;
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

/* Parallel-axis term m (|d|^2 E - d d^T), added to a symmetric I. */
static inline void add_shift(double I[9], double m, const double d[3])
{
    const double mx = m * d[0], my = m * d[1], mz = m * d[2];
    const double xy = -mx * d[1], xz = -mx * d[2], yz = -my * d[2];
    I[0] += my * d[1] + mz * d[2];
    I[4] += mx * d[0] + mz * d[2];
    I[8] += mx * d[0] + my * d[1];
    I[1] += xy; I[3] += xy;
    I[2] += xz; I[6] += xz;
    I[5] += yz; I[7] += yz;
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
    memcpy(out->inertia_origin, out->inertia, sizeof out->inertia);
    add_shift(out->inertia_origin, mass, com);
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
 * Kinematics: inertial frames row by row (poses, Jacobians)
 * ====================================================================== */

/* cos and sin of every row angle q + theta_offset, computed once per active
 * joint (Arm-b's passive rows share the angle of their active joint). */
typedef struct {
    double c[SAT_NQ], s[SAT_NQ];
} joint_trig;

static void trig_arm_a(joint_trig *t, const sat_model *m, const double q[SAT_NQ])
{
    for (int i = 0; i < SAT_NA; ++i) {
        const double th = q[i] + m->arm_a_row[i].theta_offset;
        t->c[i] = cos(th);
        t->s[i] = sin(th);
    }
}

static void trig_arm_b(joint_trig *t, const sat_model *m, const double q[SAT_NQ])
{
    for (int i = SAT_NA; i < SAT_NQ; i += 2) {
        const double tp = q[i] + m->arm_b_pitch.theta_offset, ty = q[i + 1] + m->arm_b_yaw.theta_offset;
        t->c[i] = cos(tp);
        t->s[i] = sin(tp);
        t->c[i + 1] = cos(ty);
        t->s[i + 1] = sin(ty);
    }
}

static void trig_init(joint_trig *t, const sat_model *m, const double q[SAT_NQ])
{
    trig_arm_a(t, m, q);
    trig_arm_b(t, m, q);
}

typedef struct {
    double R[9];   /* frame -> inertial */
    double s[3];   /* origin relative to the base CoM (inertial axes) */
} frame;

static void frame_start(frame *f, const sat_base *b, const double mount_R[9], const double mount_p[3])
{
    matmul(b->R, mount_R, f->R);
    matvec(b->R, mount_p, f->s);
}

/* Through one D-H row: R <- R Rz(theta) Rx(alpha), s <- s + R [a c, a s, d]. */
static void frame_advance(frame *f, const sat_row *row, double ct, double st)
{
    const double ca = row->cos_alpha, sa = row->sin_alpha;
    for (int i = 0; i < 3; ++i) {
        const double x = f->R[3 * i], y = f->R[3 * i + 1], z = f->R[3 * i + 2];
        const double u = -st * x + ct * y;
        const double xn = ct * x + st * y;
        f->R[3 * i] = xn;
        f->R[3 * i + 1] = ca * u + sa * z;
        f->R[3 * i + 2] = -sa * u + ca * z;
        f->s[i] += row->a * xn + row->d * z;
    }
}

/* ======================================================================
 * Dynamics (paper §3): recursion in each body's own frame
 *
 * Only the base is free; the joints are prescribed. The outward recursion
 * gives each body's angular velocity and acceleration and the acceleration
 * of a point fixed in it; the body's inertial wrench about that point is
 *     f = m a_O + wd x h + w x (w x h),   n = h x a_O + I_O wd + w x I_O w
 * (h = m (c - O) its first moment, I_O its inertia about O). The inward
 * recursion carries the sum of these to the chain's mount; the wrench the
 * arm exerts on the base is minus it, and it equals the base wrench of the
 * inward force recursion of newton_euler.py. The same inward sweep
 * accumulates the locked composite inertia (mass, first moment, inertia
 * about the mount) and, at velocity level, the momentum (m v_O + w x h,
 * h x v_O + I_O w).
 *
 * Frames: Arm-a row i maps frame {i-1} to {i} with Rz(theta) Rx(alpha); its
 * body is constant in {i}. Arm-b: the 6 universal joints of a segment have
 * the same angles, so their geometry and inertias are the same in the frame
 * of the link before each UJ: they are computed once per segment (sat_uj),
 * and one step of the recursion crosses a whole UJ (cross + link), with a
 * full 3x3 rotation R_u = R_pitch R_yaw. No trig and no inertia rotation
 * per row.
 * ====================================================================== */

/* DYN_MOMENT: only the mass and first moment of the composite (J.m, J.h; J.I left zero), computed as
 * DYN_INERTIA computes them (bit for bit), without the 3x3 congruences of the inertia. */
enum { DYN_ACC = 1, DYN_VEL = 2, DYN_INERTIA = 4, DYN_MOMENT = 8 };

/* A body set about a point: mass, first moment, inertia (all in one frame). */
typedef struct {
    double m, h[3], I[9];
} inertia_at;

/* In the frame of one chain's mount, about its origin. */
typedef struct {
    double w[6];       /* DYN_ACC: inertial wrench [f; n]; DYN_VEL: momentum [P; L] */
    inertia_at J;      /* DYN_INERTIA (DYN_MOMENT: m and h only) */
} chain_sums;

/* out = S v for a symmetric S (upper triangle read) */
static inline void symvec(const double S[9], const double v[3], double out[3])
{
    const double s00 = S[0], s01 = S[1], s02 = S[2], s11 = S[4], s12 = S[5], s22 = S[8];
    const double x = s00 * v[0] + s01 * v[1] + s02 * v[2];
    const double y = s01 * v[0] + s11 * v[1] + s12 * v[2];
    const double z = s02 * v[0] + s12 * v[1] + s22 * v[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

/* out = R^T v */
static inline void mattvec(const double R[9], const double v[3], double out[3])
{
    const double x = R[0] * v[0] + R[3] * v[1] + R[6] * v[2];
    const double y = R[1] * v[0] + R[4] * v[1] + R[7] * v[2];
    const double z = R[2] * v[0] + R[5] * v[1] + R[8] * v[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

/* Rrel = Rz(theta) Rx(alpha) of a D-H row as a 3x3 matrix. */
static void row_rotation(const sat_row *row, double ct, double st, double R[9])
{
    const double ca = row->cos_alpha, sa = row->sin_alpha;
    R[0] = ct; R[1] = -st * ca; R[2] = st * sa;
    R[3] = st; R[4] = ct * ca;  R[5] = -ct * sa;
    R[6] = 0;  R[7] = sa;       R[8] = ca;
}

/* a point fixed in a body: a_P = a_O + wd x r + w x (w x r) (or, with wd = NULL, v_P = v_O + w x r) */
static inline void point_motion(const double aO[3], const double w[3], const double wd[3], const double r[3],
                                double out[3])
{
    double t[3], u[3];
    cross3(w, r, t);
    if (wd == NULL) {
        for (int i = 0; i < 3; ++i)
            out[i] = aO[i] + t[i];
        return;
    }
    cross3(w, t, u);
    cross3(wd, r, t);
    for (int i = 0; i < 3; ++i)
        out[i] = aO[i] + t[i] + u[i];
}

/* Inertial wrench of a body about a point O of it (mode DYN_ACC), or its momentum (DYN_VEL):
 *   f = m a_O + wd x h + w x (w x h),  n = h x a_O + I wd + w x I w;   P = m v_O + w x h,  L = h x v_O + I w.
 * aO: acceleration (or velocity) of O; h, I: first moment and inertia about O (I symmetric). Writes out[6]. */
static inline void body_wrench(int mode, double m, const double *restrict h, const double *restrict I,
                               const double *restrict aO, const double *restrict w, const double *restrict wd,
                               double *restrict out)
{
    double Iw[3], t[3], u[3];
    symvec(I, w, Iw);
    cross3(w, h, t);
    cross3(h, aO, u);
    if (mode == DYN_VEL) {
        for (int i = 0; i < 3; ++i) {
            out[i] = m * aO[i] + t[i];
            out[3 + i] = u[i] + Iw[i];
        }
        return;
    }
    double e[3], g[3], Iwd[3], v[3];
    cross3(w, t, e);
    cross3(wd, h, v);
    symvec(I, wd, Iwd);
    cross3(w, Iw, g);
    for (int i = 0; i < 3; ++i) {
        out[i] = m * aO[i] + v[i] + e[i];
        out[3 + i] = u[i] + Iwd[i] + g[i];
    }
}

/* Carry a wrench (or momentum) given about O' = O + p, in a frame rotated by R, to O: out += [R f; R n + p x R f]. */
static inline void wrench_carry(const double R[9], const double p[3], const double in[6], double out[6])
{
    double f[3], n[3], t[3];
    matvec(R, in, f);
    matvec(R, in + 3, n);
    cross3(p, f, t);
    for (int i = 0; i < 3; ++i) {
        out[i] += f[i];
        out[3 + i] += n[i] + t[i];
    }
}

/* I += m (|d|^2 E - d d^T) + 2 (d . h) E - d h^T - h d^T: the inertia about O of a body set whose
 * inertia about O + d was I (h: its first moment about O + d). I symmetric. */
static inline void inertia_shift(double I[9], double m, const double d[3], const double h[3])
{
    const double g0 = m * d[0] + 2.0 * h[0], g1 = m * d[1] + 2.0 * h[1], g2 = m * d[2] + 2.0 * h[2];
    /* diagonal: sum_{k != i} d_k g_k; off-diagonal (i, j): -(m d_i d_j + d_i h_j + h_i d_j) */
    const double p0 = d[0] * g0, p1 = d[1] * g1, p2 = d[2] * g2;
    I[0] += p1 + p2;
    I[4] += p0 + p2;
    I[8] += p0 + p1;
    const double o01 = -(m * d[0] * d[1] + d[0] * h[1] + h[0] * d[1]);
    const double o02 = -(m * d[0] * d[2] + d[0] * h[2] + h[0] * d[2]);
    const double o12 = -(m * d[1] * d[2] + d[1] * h[2] + h[1] * d[2]);
    I[1] += o01; I[3] += o01;
    I[2] += o02; I[6] += o02;
    I[5] += o12; I[7] += o12;
}

/* Carry a body set (in) about O + p, rotated by R, to O, and add it to out. */
static void inertia_carry(const double R[9], const double p[3], const inertia_at *in, inertia_at *out)
{
    double I[9], h[3];
    congruence(R, in->I, I);
    matvec(R, in->h, h);
    inertia_shift(I, in->m, p, h);
    out->m += in->m;
    for (int i = 0; i < 3; ++i)
        out->h[i] += h[i] + in->m * p[i];
    for (int i = 0; i < 9; ++i)
        out->I[i] += I[i];
}

/* The mass and first moment part of inertia_carry alone (the same operations: the same bits). */
static void moment_carry(const double R[9], const double p[3], const inertia_at *in, inertia_at *out)
{
    double h[3];
    matvec(R, in->h, h);
    out->m += in->m;
    for (int i = 0; i < 3; ++i)
        out->h[i] += h[i] + in->m * p[i];
}

/* inertia: DYN_INERTIA (all) or DYN_MOMENT (mass and first moment) */
static inline void composite_carry(const double R[9], const double p[3], const inertia_at *in, inertia_at *out,
                                   int inertia)
{
    if (inertia == DYN_INERTIA)
        inertia_carry(R, p, in, out);
    else
        moment_carry(R, p, in, out);
}


/* --- Arm-b: constants of one segment's universal joints (paper: passive joints mirror the active one)
 *
 * A UJ (cross + link) is treated as one composite body moving rigidly with
 * the cross (origin O_j fixed in it, angular velocity w_c), plus the motion
 * of the link relative to the cross: rotation about the yaw axis k_y through
 * O_c with rate yd (delta = k_y yd) and, seen from the cross, angular
 * acceleration kappa = k_y ydd. For a link point y from O_c:
 *   v = v_rigid + delta x y,   a = a_rigid + kappa x y + delta x (delta x y) + 2 w_c x (delta x y).
 * Summed over the link (first moment h_l, inertia I_l about O_c, r = p_c + y):
 *   f_rel = kappa x h_l + delta x (delta x h_l) + 2 w_c x (delta x h_l)
 *   n_rel = p_c x [kappa x h_l + delta x (delta x h_l)] + I_l kappa + delta x I_l delta + N w_c,
 *   N = -2 [delta] Y - 2 [p_c][delta x h_l],  Y = sum m y y^T = tr(I_l)/2 E - I_l,
 * using sum m y x (w x (delta x y)) = -[delta] Y w. Everything but w_c is a
 * constant of the segment for this call, so a UJ costs one rigid-body wrench
 * plus a cross product and a 3x3 product. */

static inline void skew_mul(const double a[3], const double M[9], double out[9])
{
    /* out = [a] M */
    for (int j = 0; j < 3; ++j) {
        const double m0 = M[j], m1 = M[3 + j], m2 = M[6 + j];
        out[j] = a[1] * m2 - a[2] * m1;
        out[3 + j] = a[2] * m0 - a[0] * m2;
        out[6 + j] = a[0] * m1 - a[1] * m0;
    }
}

static void uj_link(sat_uj *u, const sat_rigid *link, double yd, double ydd, int mode)
{
    /* link (body of the yaw row, frame {j+1}) about O_c, in frame {j}; and the whole UJ about O_j */
    double g[3], d[3], I[9];
    matvec(u->Ru, link->com, g);
    for (int i = 0; i < 3; ++i) {
        g[i] += u->pu[i];                  /* link CoM in {j} */
        d[i] = g[i] - u->pc[i];
        u->hl[i] = link->mass * d[i];
    }
    congruence(u->Ru, link->inertia, I);
    memcpy(u->Il, I, sizeof I);
    add_shift(u->Il, link->mass, d);
    u->ml = link->mass;
    u->mu = u->mc + link->mass;
    for (int i = 0; i < 3; ++i)
        u->hu[i] = u->hc[i] + link->mass * g[i];
    for (int i = 0; i < 9; ++i)
        u->Iu[i] = u->Ic[i] + I[i];
    add_shift(u->Iu, link->mass, g);
    if (!(mode & (DYN_ACC | DYN_VEL)))
        return;

    /* relative motion of the link in the cross */
    double delta[3], kappa[3], t[3], e[3], Id[3];
    for (int i = 0; i < 3; ++i) {
        delta[i] = u->ky[i] * yd;
        kappa[i] = u->ky[i] * ydd;
        u->delta[i] = delta[i];
    }
    cross3(delta, u->hl, u->c1);                        /* delta x h_l */
    cross3(delta, u->qc, u->v_next);                    /* delta x (O_c -> O_{j+1}) */
    matvec(u->Il, delta, Id);
    if (mode == DYN_VEL) {
        cross3(u->pc, u->c1, t);
        for (int i = 0; i < 3; ++i)
            u->l_rel[i] = t[i] + Id[i];                 /* momentum: P_rel = c1, L_rel = p_c x c1 + I_l delta */
        return;
    }
    cross3(kappa, u->hl, t);
    cross3(delta, u->c1, e);
    for (int i = 0; i < 3; ++i)
        u->f_rel[i] = t[i] + e[i];
    double Ik[3], dId[3];
    cross3(u->pc, u->f_rel, t);
    matvec(u->Il, kappa, Ik);
    cross3(delta, Id, dId);
    for (int i = 0; i < 3; ++i)
        u->n_rel[i] = t[i] + Ik[i] + dId[i];
    double Y[9], A[9], B[9];
    const double half_tr = 0.5 * (u->Il[0] + u->Il[4] + u->Il[8]);
    for (int i = 0; i < 9; ++i)
        Y[i] = -u->Il[i];
    Y[0] += half_tr;
    Y[4] += half_tr;
    Y[8] += half_tr;
    skew_mul(delta, Y, A);
    double S[9] = {0, -u->c1[2], u->c1[1], u->c1[2], 0, -u->c1[0], -u->c1[1], u->c1[0], 0};
    skew_mul(u->pc, S, B);
    for (int i = 0; i < 9; ++i)
        u->N[i] = -2.0 * (A[i] + B[i]);
    /* next frame origin: a_rel = kappa x q + delta x (delta x q) (+ 2 w_c x (delta x q) at run time) */
    cross3(kappa, u->qc, t);
    cross3(delta, u->v_next, e);
    for (int i = 0; i < 3; ++i) {
        u->a_next[i] = t[i] + e[i];
        u->kappa[i] = kappa[i];
    }
}

static void uj_segment(sat_uj *u, const sat_model *m, double cp, double sp, double cy, double sy, double yd,
                       double ydd, int mode)
{
    const sat_row *p = &m->arm_b_pitch, *y = &m->arm_b_yaw;
    double Rp[9], Ry[9], t[3], g[3];
    row_rotation(p, cp, sp, Rp);
    row_rotation(y, cy, sy, Ry);
    matmul(Rp, Ry, u->Ru);
    u->pc[0] = p->a * cp;                  /* cross origin (on the yaw axis) in {j} */
    u->pc[1] = p->a * sp;
    u->pc[2] = p->d;
    const double py[3] = {y->a * cy, y->a * sy, y->d};
    matvec(Rp, py, t);
    for (int i = 0; i < 3; ++i) {
        u->pu[i] = u->pc[i] + t[i];        /* origin of the next link frame {j+1} in {j} */
        u->qc[i] = t[i];                   /* O_c -> O_{j+1} */
        u->ky[i] = Rp[3 * i + 2];          /* yaw axis = z of the cross frame */
    }
    /* cross about O_j, in {j} */
    const sat_rigid *c = &m->arm_b_cross;
    matvec(Rp, c->com, g);
    for (int i = 0; i < 3; ++i) {
        g[i] += u->pc[i];
        u->hc[i] = c->mass * g[i];
    }
    u->mc = c->mass;
    congruence(Rp, c->inertia, u->Ic);
    add_shift(u->Ic, c->mass, g);
    uj_link(u, &m->arm_b_link, yd, ydd, mode);
}

/* --- one chain, outward then inward
 * mode: DYN_ACC, DYN_VEL or 0 (no wrench); inertia: DYN_INERTIA (mass, first moment, inertia),
 * DYN_MOMENT (mass and first moment) or 0. */

typedef struct {
    double w[3], wd[3], a[3];  /* angular velocity, acceleration, acceleration (DYN_VEL: velocity) of the origin */
} motion;

static void chain_motion_start(motion *x, const sat_base *b, const double acc[6], const double Rm[9],
                               const double rho[3], int mode)
{
    double t[3], u[3], a[3];
    mattvec(Rm, b->w, x->w);
    cross3(b->w, rho, t);
    if (mode == DYN_VEL) {
        for (int i = 0; i < 3; ++i)
            a[i] = b->v[i] + t[i];
        mattvec(Rm, a, x->a);
        memset(x->wd, 0, sizeof x->wd);
        return;
    }
    cross3(b->w, t, u);
    for (int i = 0; i < 3; ++i)
        a[i] = u[i];
    if (acc != NULL) {
        cross3(acc + 3, rho, t);
        for (int i = 0; i < 3; ++i)
            a[i] += acc[i] + t[i];
        mattvec(Rm, acc + 3, x->wd);
    } else {
        memset(x->wd, 0, sizeof x->wd);
    }
    mattvec(Rm, a, x->a);
}

static void arm_a_pass(const sat_model *m, sat_data *d, const joint_trig *tr, const motion *x0, const double qd[SAT_NQ],
                       const double qdd[SAT_NQ], int mode, int inertia, chain_sums *out)
{
    motion x = *x0;
    double (*wr)[6] = d->unit_w;
    const int dyn = mode & (DYN_ACC | DYN_VEL);
    /* outward, in each body's frame {i}, about O_i */
    for (int i = 0; i < SAT_NA && dyn; ++i) {
        const sat_row *row = &m->arm_a_row[i];
        const double ct = tr->c[i], st = tr->s[i], ca = row->cos_alpha, sa = row->sin_alpha;
        double w[3] = {x.w[0], x.w[1], x.w[2] + qd[i]};                /* w_i = w_{i-1} + z qd, in {i-1} */
        double wd[3] = {0, 0, 0};
        if (mode == DYN_ACC) {
            wd[0] = x.wd[0] + x.w[1] * qd[i];                            /* + w_{i-1} x z qd */
            wd[1] = x.wd[1] - x.w[0] * qd[i];
            wd[2] = x.wd[2] + qdd[i];
        }
        /* to {i}: Rrel^T = Rx(-alpha) Rz(-theta) */
#define TO_CHILD(v, out_)                                                                     \
        do {                                                                                  \
            const double x_ = ct * (v)[0] + st * (v)[1], y_ = -st * (v)[0] + ct * (v)[1];   \
            (out_)[0] = x_;                                                                   \
            (out_)[1] = ca * y_ + sa * (v)[2];                                                \
            (out_)[2] = -sa * y_ + ca * (v)[2];                                               \
        } while (0)
        TO_CHILD(w, x.w);
        TO_CHILD(wd, x.wd);
        double a[3];
        TO_CHILD(x.a, a);
#undef TO_CHILD
        const double pstar[3] = {row->a, row->d * sa, row->d * ca};     /* O_{i-1} -> O_i in {i} */
        point_motion(a, x.w, mode == DYN_ACC ? x.wd : NULL, pstar, x.a);
        const sat_rigid *b = &m->arm_a_body[i];
        body_wrench(mode, b->mass, b->mcom, b->inertia_origin, x.a, x.w, x.wd, wr[i]);
    }
    /* inward, back to the mount frame {0} */
    memset(out, 0, sizeof *out);
    double tail[6] = {0, 0, 0, 0, 0, 0};
    inertia_at J = {0, {0, 0, 0}, {0, 0, 0, 0, 0, 0, 0, 0, 0}};
    for (int i = SAT_NA - 1; i >= 0; --i) {
        const sat_row *row = &m->arm_a_row[i];
        const sat_rigid *b = &m->arm_a_body[i];
        double R[9];
        const double p[3] = {row->a * tr->c[i], row->a * tr->s[i], row->d};   /* O_i in {i-1} */
        row_rotation(row, tr->c[i], tr->s[i], R);
        if (dyn) {
            for (int k = 0; k < 6; ++k)
                tail[k] += wr[i][k];
            double t[6] = {0, 0, 0, 0, 0, 0};
            wrench_carry(R, p, tail, t);
            memcpy(tail, t, sizeof t);
        }
        if (inertia) {
            inertia_at c = {0, {0, 0, 0}, {0, 0, 0, 0, 0, 0, 0, 0, 0}};
            J.m += b->mass;
            for (int k = 0; k < 3; ++k)
                J.h[k] += b->mcom[k];
            if (inertia == DYN_INERTIA)
                for (int k = 0; k < 9; ++k)
                    J.I[k] += b->inertia_origin[k];
            composite_carry(R, p, &J, &c, inertia);
            J = c;
        }
    }
    memcpy(out->w, tail, sizeof tail);
    out->J = J;
}

static void arm_b_pass(const sat_model *m, sat_data *d, const joint_trig *tr, const motion *x0, const double qd[SAT_NQ],
                       const double qdd[SAT_NQ], int mode, int inertia, chain_sums *out)
{
    enum { NU = SAT_NB_SEG * SAT_NB_UJ };
    const int acc = mode == DYN_ACC;
    for (int s = 0; s < SAT_NB_SEG; ++s) {
        const int j = SAT_NA + 2 * s;
        uj_segment(&d->uj[s], m, tr->c[j], tr->s[j], tr->c[j + 1], tr->s[j + 1], mode ? qd[j + 1] : 0.0,
                   acc ? qdd[j + 1] : 0.0, mode);
    }
    d->uj_last = d->uj[SAT_NB_SEG - 1];
    uj_link(&d->uj_last, &m->arm_b_last, mode ? qd[SAT_NQ - 1] : 0.0, acc ? qdd[SAT_NQ - 1] : 0.0, mode);

    double (*wr)[6] = d->unit_w;
    motion x = *x0;
    for (int n = 0; n < NU && mode; ++n) {
        const int s = n / SAT_NB_UJ;
        const sat_uj *u = (n == NU - 1) ? &d->uj_last : &d->uj[s];
        const double pd = qd[SAT_NA + 2 * s];
        /* cross: w_c = w + z pd, wd_c = wd + z pdd + w x z pd (all in {j}) */
        const double wc[3] = {x.w[0], x.w[1], x.w[2] + pd};
        double *w6 = wr[n], t[3], a[3], wl[3];
        for (int i = 0; i < 3; ++i)
            wl[i] = wc[i] + u->delta[i];
        if (acc) {
            const double wdc[3] = {x.wd[0] + x.w[1] * pd, x.wd[1] - x.w[0] * pd, x.wd[2] + qdd[SAT_NA + 2 * s]};
            double wh[3], e[3], g[3], Iw[3], Iwd[3], wdl[3];
            /* UJ locked, moving with the cross (body_wrench), plus the link's motion relative to the cross:
             * f = m a + wd_c x h + w_c x (w_c x h + 2 c1) + f_rel
             * n = h x a + I wd_c + w_c x I w_c + N w_c + n_rel */
            cross3(wc, u->hu, wh);
            for (int i = 0; i < 3; ++i)
                wh[i] += 2.0 * u->c1[i];
            cross3(wc, wh, e);
            cross3(wdc, u->hu, g);
            for (int i = 0; i < 3; ++i)
                w6[i] = u->mu * x.a[i] + g[i] + e[i] + u->f_rel[i];
            symvec(u->Iu, wc, Iw);
            symvec(u->Iu, wdc, Iwd);
            cross3(wc, Iw, e);
            cross3(u->hu, x.a, g);
            matvec(u->N, wc, t);                                             /* N is not symmetric */
            for (int i = 0; i < 3; ++i)
                w6[3 + i] = g[i] + Iwd[i] + e[i] + t[i] + u->n_rel[i];
            /* the link: wd_l = wd_c + kappa + w_c x delta */
            cross3(wc, u->delta, t);
            for (int i = 0; i < 3; ++i)
                wdl[i] = wdc[i] + u->kappa[i] + t[i];
            /* O_{j+1}: a + wd_c x p_u + w_c x (w_c x p_u + 2 delta x q) + a_rel */
            cross3(wc, u->pu, wh);
            for (int i = 0; i < 3; ++i)
                wh[i] += 2.0 * u->v_next[i];
            cross3(wc, wh, e);
            cross3(wdc, u->pu, g);
            for (int i = 0; i < 3; ++i)
                a[i] = x.a[i] + g[i] + e[i] + u->a_next[i];
            mattvec(u->Ru, wdl, x.wd);                                       /* into {j+1} */
        } else {
            body_wrench(DYN_VEL, u->mu, u->hu, u->Iu, x.a, wc, NULL, w6);
            for (int i = 0; i < 3; ++i) {
                w6[i] += u->c1[i];
                w6[3 + i] += u->l_rel[i];
            }
            point_motion(x.a, wc, NULL, u->pu, a);
            for (int i = 0; i < 3; ++i)
                a[i] += u->v_next[i];
        }
        mattvec(u->Ru, wl, x.w);
        mattvec(u->Ru, a, x.a);
    }
    memset(out, 0, sizeof *out);
    double tail[6] = {0, 0, 0, 0, 0, 0};
    inertia_at J = {0, {0, 0, 0}, {0, 0, 0, 0, 0, 0, 0, 0, 0}};
    for (int n = NU - 1; n >= 0; --n) {
        const sat_uj *u = (n == NU - 1) ? &d->uj_last : &d->uj[n / SAT_NB_UJ];
        if (mode) {
            double t[6];
            memcpy(t, wr[n], sizeof t);
            wrench_carry(u->Ru, u->pu, tail, t);
            memcpy(tail, t, sizeof t);
        }
        if (inertia) {
            inertia_at c = {u->mu, {u->hu[0], u->hu[1], u->hu[2]}, {0}};
            if (inertia == DYN_INERTIA)
                memcpy(c.I, u->Iu, sizeof c.I);
            if (n < NU - 1)
                composite_carry(u->Ru, u->pu, &J, &c, inertia);
            J = c;
        }
    }
    memcpy(out->w, tail, sizeof tail);
    out->J = J;
}

/* Both arms: sums in inertial axes, moments and inertia about the base CoM. */
typedef struct {
    double w[6];          /* sum of inertial wrenches (DYN_ACC) or momentum (DYN_VEL) */
    inertia_at J;         /* arms' mass, first moment, inertia */
} arm_sums;

/* tr: the joint trig of q (trig_init). mode: DYN_ACC or DYN_VEL or neither, and DYN_INERTIA or DYN_MOMENT. */
static void arms_trig(const sat_model *m, sat_data *d, const sat_base *b, const double acc[6], const joint_trig *tr,
                      const double qd[SAT_NQ], const double qdd[SAT_NQ], int mode, arm_sums *out)
{
    static const double zero[SAT_NQ];       /* qd, qdd given as NULL: at rest */
    memset(out, 0, sizeof *out);
    if (qd == NULL)
        qd = zero;
    if (qdd == NULL)
        qdd = zero;
    const int inertia = (mode & DYN_INERTIA) ? DYN_INERTIA : (mode & DYN_MOMENT);
    const int dyn = mode & (DYN_ACC | DYN_VEL);
    for (int arm = 0; arm < 2; ++arm) {
        const double *mR = arm ? m->arm_b_mount_R : m->arm_a_mount_R;
        const double *mp = arm ? m->arm_b_mount_p : m->arm_a_mount_p;
        double Rm[9], rho[3];
        matmul(b->R, mR, Rm);                 /* mount frame -> inertial */
        matvec(b->R, mp, rho);                /* mount origin from the base CoM */
        motion x0;
        memset(&x0, 0, sizeof x0);
        if (dyn)
            chain_motion_start(&x0, b, acc, Rm, rho, dyn);
        chain_sums cs;
        if (arm)
            arm_b_pass(m, d, tr, &x0, qd, qdd, dyn, inertia, &cs);
        else
            arm_a_pass(m, d, tr, &x0, qd, qdd, dyn, inertia, &cs);
        if (dyn)
            wrench_carry(Rm, rho, cs.w, out->w);
        if (inertia)
            composite_carry(Rm, rho, &cs.J, &out->J, inertia);
    }
}

static void arms(const sat_model *m, sat_data *d, const sat_base *b, const double acc[6], const double q[SAT_NQ],
                 const double qd[SAT_NQ], const double qdd[SAT_NQ], int mode, arm_sums *out)
{
    joint_trig tr;
    trig_init(&tr, m, q);
    arms_trig(m, d, b, acc, &tr, qd, qdd, mode, out);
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

/* ======================================================================
 * Public API
 * ====================================================================== */

SATDYN_API void sat_forward_dynamics(const sat_model *model, sat_data *data, const sat_base *base,
                                     const double q[SAT_NQ], const double qd[SAT_NQ], const double qdd[SAT_NQ],
                                     const double wrench_ext[6], const double h_wheels[3], double acc[6])
{
    arm_sums S;
    arms(model, data, base, NULL, q, qd, qdd, DYN_ACC | DYN_INERTIA, &S);

    /* reaction at zero base acceleration, and the arms' composite inertia */
    for (int i = 0; i < 6; ++i)
        data->reaction0[i] = -S.w[i];
    spatial_from_sums(S.J.m, S.J.h, S.J.I, data->H_arms);

    /* whole system: add the base (its CoM is the reference point) */
    double Jb[9], Jsys[9];
    congruence(base->R, model->base.inertia, Jb);
    for (int i = 0; i < 9; ++i)
        Jsys[i] = S.J.I[i] + Jb[i];
    const double M = S.J.m + model->base.mass;
    spatial_from_sums(M, S.J.h, Jsys, data->H);

    /* bias wrench b: base balance residual at zero acceleration (plant/newton_euler.py):
     * b = [0; w x (J_b w + R h_w)] - reaction0;   H acc = W_ext - b */
    double Jw[3], g[3];
    matvec(Jb, base->w, Jw);
    if (h_wheels != NULL) {
        double hb[3];
        matvec(base->R, h_wheels, hb);
        for (int i = 0; i < 3; ++i)
            Jw[i] += hb[i];
    }
    cross3(base->w, Jw, g);
    double rhs[6];
    for (int i = 0; i < 3; ++i) {
        rhs[i] = (wrench_ext ? wrench_ext[i] : 0.0) + data->reaction0[i];
        rhs[3 + i] = (wrench_ext ? wrench_ext[3 + i] : 0.0) + data->reaction0[3 + i] - g[i];
    }

    /* solve [[M E, -[h]], [[h], J]] [a; alpha] = [F; T] by the Schur complement:
     * a = (F + h x alpha) / M;  (J + [h][h] / M) alpha = T - h x F / M  (J about the system CoM, SPD) */
    const double *h = S.J.h;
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
    arm_sums S;
    arms(model, data, base, acc, q, qd, qdd, DYN_ACC, &S);
    for (int i = 0; i < 6; ++i)
        wrench[i] = -S.w[i];
}

SATDYN_API void sat_composite_inertia(const sat_model *model, sat_data *data, const sat_base *base,
                                      const double q[SAT_NQ], double H[36])
{
    arm_sums S;
    double Jb[9];
    arms(model, data, base, NULL, q, NULL, NULL, DYN_INERTIA, &S);
    congruence(base->R, model->base.inertia, Jb);
    for (int i = 0; i < 9; ++i)
        S.J.I[i] += Jb[i];
    spatial_from_sums(S.J.m + model->base.mass, S.J.h, S.J.I, H);
}

SATDYN_API const double *sat_data_reaction(const sat_data *data) { return data->reaction; }
SATDYN_API const double *sat_data_H(const sat_data *data) { return data->H; }

/* P, L (about the inertial origin) from the arms' momentum S.w (DYN_VEL) */
static void momentum_from_sums(const sat_model *model, const sat_base *base, const arm_sums *S,
                               const double h_wheels[3], double P[3], double L[3])
{
    double Jb[9], Jw[3], u[3];
    congruence(base->R, model->base.inertia, Jb);
    matvec(Jb, base->w, Jw);
    for (int i = 0; i < 3; ++i) {
        P[i] = S->w[i] + model->base.mass * base->v[i];
        L[i] = S->w[3 + i] + Jw[i];       /* about the base CoM so far */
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

SATDYN_API void sat_momentum(const sat_model *model, sat_data *data, const sat_base *base,
                             const double q[SAT_NQ], const double qd[SAT_NQ], const double h_wheels[3],
                             double P[3], double L[3])
{
    arm_sums S;
    arms(model, data, base, NULL, q, qd, NULL, DYN_VEL, &S);
    momentum_from_sums(model, base, &S, h_wheels, P, L);
}

/* the system CoM from the arms' mass and first moment S.J (DYN_INERTIA or DYN_MOMENT) */
static void com_from_sums(const sat_model *model, const sat_base *base, const arm_sums *S, double com[3])
{
    const double M = S->J.m + model->base.mass;
    for (int i = 0; i < 3; ++i)
        com[i] = base->r[i] + S->J.h[i] / M;
}

SATDYN_API void sat_center_of_mass(const sat_model *model, sat_data *data, const sat_base *base,
                                   const double q[SAT_NQ], double com[3])
{
    arm_sums S;
    arms(model, data, base, NULL, q, NULL, NULL, DYN_MOMENT, &S);
    com_from_sums(model, base, &S, com);
}

/* Arm-a frame {7} from the trig of q (trig_arm_a or trig_init); see sat_arm_a_tip. */
static void arm_a_tip_trig(const sat_model *model, const sat_base *base, const joint_trig *tr, double p[3],
                           double R[9], double J[6 * SAT_NA])
{
    frame f;
    double ax[SAT_NA][3], org[SAT_NA][3];
    frame_start(&f, base, model->arm_a_mount_R, model->arm_a_mount_p);
    for (int i = 0; i < SAT_NA; ++i) {
        ax[i][0] = f.R[2];
        ax[i][1] = f.R[5];
        ax[i][2] = f.R[8];
        memcpy(org[i], f.s, sizeof org[i]);
        frame_advance(&f, &model->arm_a_row[i], tr->c[i], tr->s[i]);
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

SATDYN_API void sat_arm_a_tip(const sat_model *model, sat_data *data, const sat_base *base,
                              const double q[SAT_NQ], double p[3], double R[9], double J[6 * SAT_NA])
{
    joint_trig tr;
    (void)data;
    trig_arm_a(&tr, model, q);
    arm_a_tip_trig(model, base, &tr, p, R, J);
}

SATDYN_API void sat_arm_b_monitoring(const sat_model *model, sat_data *data, const sat_base *base,
                                     const double q[SAT_NQ], double p[3], double R[9], double J[6 * SAT_NB])
{
    frame f;
    joint_trig tr;
    /* per active column: sum of axes k and of k x s (s = row origin); J_lin = (sum k) x P - sum k x s */
    double ksum[SAT_NB][3], kxs[SAT_NB][3];
    (void)data;
    trig_arm_b(&tr, model, q);
    memset(ksum, 0, sizeof ksum);
    memset(kxs, 0, sizeof kxs);
    frame_start(&f, base, model->arm_b_mount_R, model->arm_b_mount_p);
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
                frame_advance(&f, r ? &model->arm_b_yaw : &model->arm_b_pitch, tr.c[SAT_NA + c], tr.s[SAT_NA + c]);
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

static void target_pose_trig(const sat_model *model, const sat_base *base, const joint_trig *tr, double p[3],
                             double R[9])
{
    double p7[3], R7[9], t[3];
    arm_a_tip_trig(model, base, tr, p7, R7, NULL);
    matvec(R7, model->target_p7, t);
    for (int i = 0; i < 3; ++i)
        p[i] = p7[i] + t[i];
    matmul(R7, model->target_R7, R);
}

SATDYN_API void sat_target_pose(const sat_model *model, sat_data *data, const sat_base *base,
                                const double q[SAT_NQ], double p[3], double R[9])
{
    joint_trig tr;
    (void)data;
    trig_arm_a(&tr, model, q);
    target_pose_trig(model, base, &tr, p, R);
}

/* One trig of q, one pass of each arm at velocity level that also sums the mass and first moment
 * (DYN_VEL | DYN_MOMENT: the two are independent sums of the same recursion), one frame chain of Arm-a;
 * each result is computed with the operations of its single call, so the numbers are the same bits. */
SATDYN_API void sat_outputs(const sat_model *model, sat_data *data, const sat_base *base, const double q[SAT_NQ],
                            const double qd[SAT_NQ], const double h_wheels[3], double p_target[3],
                            double R_target[9], double P[3], double L[3], double com[3])
{
    joint_trig tr;
    arm_sums S;
    trig_init(&tr, model, q);
    target_pose_trig(model, base, &tr, p_target, R_target);
    arms_trig(model, data, base, NULL, &tr, qd, NULL, DYN_VEL | DYN_MOMENT, &S);
    momentum_from_sums(model, base, &S, h_wheels, P, L);
    com_from_sums(model, base, &S, com);
}
