/*
 * satdyn: dynamics core of the combined system. See satdyn.h for the
 * conventions; the numpy reference is plant/newton_euler.py.
 *
 * Pure C11 + libm. No allocation, no global or static mutable state.
 */
#include "satdyn.h"

#include <math.h>
#include <string.h>

#include "spatial.h"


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
    sp_matmul(b->R, mount_R, f->R);
    sp_matvec(b->R, mount_p, f->s);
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
 *
 * The steps, tagged [NE1]..[NE7] where the code does them, with the paper's
 * numbers and the same step of the numpy reference (plant/newton_euler.py,
 * chain_recursion and the functions after it). The paper numbers the lumped
 * bodies (Eq. 18-19) and the arms' wrench on the base (Eq. 20); the recursion
 * itself is its §3, unnumbered in docs/reference-model.md:
 *   [NE1] chain start: the mount frame {0} moves with the base:
 *         w_0 = w_b, wd_0 = alpha_b, a_O0 = a_b + alpha_b x rho + w_b x (w_b x rho)
 *         (§3; chain_recursion "chain frame {0} on the base")
 *   [NE2] outward, angular: w_i = w_{i-1} + k_i qd_i,
 *         wd_i = wd_{i-1} + k_i qdd_i + w_{i-1} x k_i qd_i   (§3; chain_recursion w_i, wd_i)
 *   [NE3] outward, linear: a_Oi = a_O(i-1) + wd_i x d_i + w_i x (w_i x d_i)
 *         (§3; chain_recursion a_o)
 *   [NE4] Newton and Euler of body i, here about its frame origin O_i:
 *         f_i = m a_Oi + wd_i x h_i + w_i x (w_i x h_i), n_i = h_i x a_Oi + I_Oi wd_i + w_i x I_Oi w_i
 *         (§3; chain_recursion F = m a_c "Newton", N = I wd + w x I w "Euler", moved to O_i)
 *   [NE5] inward: the wrench of bodies i..n carried to O_(i-1) and summed,
 *         f = f_i + f_tail, n = n_i + n_tail + d_i x f_tail     (§3; chain_recursion st.f, st.n)
 *   [NE6] the arms' wrench on the base: minus both chains' sums at their mounts, moment about
 *         the base CoM (Eq. 20; _reaction_from, reaction_wrench)
 *   [NE7] base forward dynamics: H acc = W_ext - b, b the base balance at zero acceleration
 *         (Eq. 20 with the base's own Euler equation; base_forward_dynamics, _base_balance)
 * The lumped bodies (Eq. 18-19: link 7 with the target, Arm-b's last link with the camera) are
 * built once, in satdyn_model.c.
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

/* Rrel = Rz(theta) Rx(alpha) of a D-H row as a 3x3 matrix. */
static void row_rotation(const sat_row *row, double ct, double st, double R[9])
{
    const double ca = row->cos_alpha, sa = row->sin_alpha;
    R[0] = ct; R[1] = -st * ca; R[2] = st * sa;
    R[3] = st; R[4] = ct * ca;  R[5] = -ct * sa;
    R[6] = 0;  R[7] = sa;       R[8] = ca;
}

/* [NE4] Inertial wrench of a body about a point O of it (mode DYN_ACC), or its momentum (DYN_VEL):
 *   f = m a_O + wd x h + w x (w x h),  n = h x a_O + I wd + w x I w;   P = m v_O + w x h,  L = h x v_O + I w.
 * aO: acceleration (or velocity) of O; h, I: first moment and inertia about O (I symmetric). Writes out[6]. */
static inline void body_wrench(int mode, double m, const double *restrict h, const double *restrict I,
                               const double *restrict aO, const double *restrict w, const double *restrict wd,
                               double *restrict out)
{
    double Iw[3], t[3], u[3];
    sp_symvec(I, w, Iw);
    sp_cross(w, h, t);
    sp_cross(h, aO, u);
    if (mode == DYN_VEL) {
        for (int i = 0; i < 3; ++i) {
            out[i] = m * aO[i] + t[i];
            out[3 + i] = u[i] + Iw[i];
        }
        return;
    }
    double e[3], g[3], Iwd[3], v[3];
    sp_cross(w, t, e);
    sp_cross(wd, h, v);
    sp_symvec(I, wd, Iwd);
    sp_cross(w, Iw, g);
    for (int i = 0; i < 3; ++i) {
        out[i] = m * aO[i] + v[i] + e[i];
        out[3 + i] = u[i] + Iwd[i] + g[i];
    }
}

/* Carry a body set (in) about O + p, rotated by R, to O, and add it to out. */
static void inertia_carry(const double R[9], const double p[3], const inertia_at *in, inertia_at *out)
{
    double I[9], h[3];
    sp_congruence(R, in->I, I);
    sp_matvec(R, in->h, h);
    sp_inertia_shift(I, in->m, p, h);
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
    sp_matvec(R, in->h, h);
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

static void uj_link(sat_uj *u, const sat_rigid *link, double yd, double ydd, int mode)
{
    /* link (body of the yaw row, frame {j+1}) about O_c, in frame {j}; and the whole UJ about O_j */
    double g[3], d[3], I[9];
    sp_matvec(u->Ru, link->com, g);
    for (int i = 0; i < 3; ++i) {
        g[i] += u->pu[i];                  /* link CoM in {j} */
        d[i] = g[i] - u->pc[i];
        u->hl[i] = link->mass * d[i];
    }
    sp_congruence(u->Ru, link->inertia, I);
    memcpy(u->Il, I, sizeof I);
    sp_parallel_axis(u->Il, link->mass, d);
    u->ml = link->mass;
    u->mu = u->mc + link->mass;
    for (int i = 0; i < 3; ++i)
        u->hu[i] = u->hc[i] + link->mass * g[i];
    for (int i = 0; i < 9; ++i)
        u->Iu[i] = u->Ic[i] + I[i];
    sp_parallel_axis(u->Iu, link->mass, g);
    if (!(mode & (DYN_ACC | DYN_VEL)))
        return;

    /* relative motion of the link in the cross */
    double delta[3], kappa[3], t[3], e[3], Id[3];
    for (int i = 0; i < 3; ++i) {
        delta[i] = u->ky[i] * yd;
        kappa[i] = u->ky[i] * ydd;
        u->delta[i] = delta[i];
    }
    sp_cross(delta, u->hl, u->c1);                        /* delta x h_l */
    sp_cross(delta, u->qc, u->v_next);                    /* delta x (O_c -> O_{j+1}) */
    sp_matvec(u->Il, delta, Id);
    if (mode == DYN_VEL) {
        sp_cross(u->pc, u->c1, t);
        for (int i = 0; i < 3; ++i)
            u->l_rel[i] = t[i] + Id[i];                 /* momentum: P_rel = c1, L_rel = p_c x c1 + I_l delta */
        return;
    }
    sp_cross(kappa, u->hl, t);
    sp_cross(delta, u->c1, e);
    for (int i = 0; i < 3; ++i)
        u->f_rel[i] = t[i] + e[i];
    double Ik[3], dId[3];
    sp_cross(u->pc, u->f_rel, t);
    sp_matvec(u->Il, kappa, Ik);
    sp_cross(delta, Id, dId);
    for (int i = 0; i < 3; ++i)
        u->n_rel[i] = t[i] + Ik[i] + dId[i];
    double Y[9], A[9], B[9];
    const double half_tr = 0.5 * (u->Il[0] + u->Il[4] + u->Il[8]);
    for (int i = 0; i < 9; ++i)
        Y[i] = -u->Il[i];
    Y[0] += half_tr;
    Y[4] += half_tr;
    Y[8] += half_tr;
    sp_skew_mul(delta, Y, A);
    double S[9];
    sp_skew(u->c1, S);
    sp_skew_mul(u->pc, S, B);
    for (int i = 0; i < 9; ++i)
        u->N[i] = -2.0 * (A[i] + B[i]);
    /* next frame origin: a_rel = kappa x q + delta x (delta x q) (+ 2 w_c x (delta x q) at run time) */
    sp_cross(kappa, u->qc, t);
    sp_cross(delta, u->v_next, e);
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
    sp_matmul(Rp, Ry, u->Ru);
    u->pc[0] = p->a * cp;                  /* cross origin (on the yaw axis) in {j} */
    u->pc[1] = p->a * sp;
    u->pc[2] = p->d;
    const double py[3] = {y->a * cy, y->a * sy, y->d};
    sp_matvec(Rp, py, t);
    for (int i = 0; i < 3; ++i) {
        u->pu[i] = u->pc[i] + t[i];        /* origin of the next link frame {j+1} in {j} */
        u->qc[i] = t[i];                   /* O_c -> O_{j+1} */
        u->ky[i] = Rp[3 * i + 2];          /* yaw axis = z of the cross frame */
    }
    /* cross about O_j, in {j} */
    const sat_rigid *c = &m->arm_b_cross;
    sp_matvec(Rp, c->com, g);
    for (int i = 0; i < 3; ++i) {
        g[i] += u->pc[i];
        u->hc[i] = c->mass * g[i];
    }
    u->mc = c->mass;
    sp_congruence(Rp, c->inertia, u->Ic);
    sp_parallel_axis(u->Ic, c->mass, g);
    uj_link(u, &m->arm_b_link, yd, ydd, mode);
}

/* --- one chain, outward then inward
 * mode: DYN_ACC, DYN_VEL or 0 (no wrench); inertia: DYN_INERTIA (mass, first moment, inertia),
 * DYN_MOMENT (mass and first moment) or 0. */

typedef struct {
    double w[3], wd[3], a[3];  /* angular velocity, acceleration, acceleration (DYN_VEL: velocity) of the origin */
} motion;

/* [NE1] the motion of a chain's mount frame (Rm: mount -> inertial, rho: mount origin from the base CoM),
 * in the mount frame: DYN_VEL velocities, else accelerations (acc NULL: zero base acceleration) */
static void chain_motion_start(motion *x, const sat_base *b, const double acc[6], const double Rm[9],
                               const double rho[3], int mode)
{
    double t[3], u[3], a[3];
    sp_mattvec(Rm, b->w, x->w);
    sp_cross(b->w, rho, t);
    if (mode == DYN_VEL) {
        for (int i = 0; i < 3; ++i)
            a[i] = b->v[i] + t[i];
        sp_mattvec(Rm, a, x->a);
        memset(x->wd, 0, sizeof x->wd);
        return;
    }
    sp_cross(b->w, t, u);
    for (int i = 0; i < 3; ++i)
        a[i] = u[i];
    if (acc != NULL) {
        sp_cross(acc + 3, rho, t);
        for (int i = 0; i < 3; ++i)
            a[i] += acc[i] + t[i];
        sp_mattvec(Rm, acc + 3, x->wd);
    } else {
        memset(x->wd, 0, sizeof x->wd);
    }
    sp_mattvec(Rm, a, x->a);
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
        /* [NE2] */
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
        sp_point_motion(a, x.w, mode == DYN_ACC ? x.wd : NULL, pstar, x.a);     /* [NE3] */
        const sat_rigid *b = &m->arm_a_body[i];
        body_wrench(mode, b->mass, b->mcom, b->inertia_origin, x.a, x.w, x.wd, wr[i]);   /* [NE4] */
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
            sp_wrench_carry(R, p, tail, t);                                     /* [NE5] */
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
        /* [NE2] cross: w_c = w + z pd, wd_c = wd + z pdd + w x z pd (all in {j}) */
        const double wc[3] = {x.w[0], x.w[1], x.w[2] + pd};
        double *w6 = wr[n], t[3], a[3], wl[3];
        for (int i = 0; i < 3; ++i)
            wl[i] = wc[i] + u->delta[i];
        if (acc) {
            const double wdc[3] = {x.wd[0] + x.w[1] * pd, x.wd[1] - x.w[0] * pd, x.wd[2] + qdd[SAT_NA + 2 * s]};
            double wh[3], e[3], g[3], Iw[3], Iwd[3], wdl[3];
            /* [NE4] UJ locked, moving with the cross (body_wrench), plus the link's motion relative to the cross:
             * f = m a + wd_c x h + w_c x (w_c x h + 2 c1) + f_rel
             * n = h x a + I wd_c + w_c x I w_c + N w_c + n_rel */
            sp_cross(wc, u->hu, wh);
            for (int i = 0; i < 3; ++i)
                wh[i] += 2.0 * u->c1[i];
            sp_cross(wc, wh, e);
            sp_cross(wdc, u->hu, g);
            for (int i = 0; i < 3; ++i)
                w6[i] = u->mu * x.a[i] + g[i] + e[i] + u->f_rel[i];
            sp_symvec(u->Iu, wc, Iw);
            sp_symvec(u->Iu, wdc, Iwd);
            sp_cross(wc, Iw, e);
            sp_cross(u->hu, x.a, g);
            sp_matvec(u->N, wc, t);                                             /* N is not symmetric */
            for (int i = 0; i < 3; ++i)
                w6[3 + i] = g[i] + Iwd[i] + e[i] + t[i] + u->n_rel[i];
            /* [NE2] the link: wd_l = wd_c + kappa + w_c x delta */
            sp_cross(wc, u->delta, t);
            for (int i = 0; i < 3; ++i)
                wdl[i] = wdc[i] + u->kappa[i] + t[i];
            /* [NE3] O_{j+1}: a + wd_c x p_u + w_c x (w_c x p_u + 2 delta x q) + a_rel */
            sp_cross(wc, u->pu, wh);
            for (int i = 0; i < 3; ++i)
                wh[i] += 2.0 * u->v_next[i];
            sp_cross(wc, wh, e);
            sp_cross(wdc, u->pu, g);
            for (int i = 0; i < 3; ++i)
                a[i] = x.a[i] + g[i] + e[i] + u->a_next[i];
            sp_mattvec(u->Ru, wdl, x.wd);                                       /* into {j+1} */
        } else {
            body_wrench(DYN_VEL, u->mu, u->hu, u->Iu, x.a, wc, NULL, w6);
            for (int i = 0; i < 3; ++i) {
                w6[i] += u->c1[i];
                w6[3 + i] += u->l_rel[i];
            }
            sp_point_motion(x.a, wc, NULL, u->pu, a);
            for (int i = 0; i < 3; ++i)
                a[i] += u->v_next[i];
        }
        sp_mattvec(u->Ru, wl, x.w);
        sp_mattvec(u->Ru, a, x.a);
    }
    memset(out, 0, sizeof *out);
    double tail[6] = {0, 0, 0, 0, 0, 0};
    inertia_at J = {0, {0, 0, 0}, {0, 0, 0, 0, 0, 0, 0, 0, 0}};
    for (int n = NU - 1; n >= 0; --n) {
        const sat_uj *u = (n == NU - 1) ? &d->uj_last : &d->uj[n / SAT_NB_UJ];
        if (mode) {
            double t[6];
            memcpy(t, wr[n], sizeof t);
            sp_wrench_carry(u->Ru, u->pu, tail, t);                             /* [NE5] */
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
        sp_matmul(b->R, mR, Rm);                 /* mount frame -> inertial */
        sp_matvec(b->R, mp, rho);                /* mount origin from the base CoM */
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
            sp_wrench_carry(Rm, rho, cs.w, out->w);   /* [NE5] to the base CoM (inertial axes); [NE6]: minus it */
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
    /* [h] in the lower-left block, minus it upper-right */
    double S[9];
    sp_skew(h, S);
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
        data->reaction0[i] = -S.w[i];                                   /* [NE6] Eq. 20 */
    spatial_from_sums(S.J.m, S.J.h, S.J.I, data->H_arms);

    /* whole system: add the base (its CoM is the reference point) */
    double Jb[9], Jsys[9];
    sp_congruence(base->R, model->base.inertia, Jb);
    for (int i = 0; i < 9; ++i)
        Jsys[i] = S.J.I[i] + Jb[i];
    const double M = S.J.m + model->base.mass;
    spatial_from_sums(M, S.J.h, Jsys, data->H);

    /* [NE7] bias wrench b: base balance residual at zero acceleration (plant/newton_euler.py):
     * b = [0; w x (J_b w + R h_w)] - reaction0;   H acc = W_ext - b */
    double Jw[3], g[3];
    sp_matvec(Jb, base->w, Jw);
    if (h_wheels != NULL) {
        double hb[3];
        sp_matvec(base->R, h_wheels, hb);
        for (int i = 0; i < 3; ++i)
            Jw[i] += hb[i];
    }
    sp_cross(base->w, Jw, g);
    double rhs[6];
    for (int i = 0; i < 3; ++i) {
        rhs[i] = (wrench_ext ? wrench_ext[i] : 0.0) + data->reaction0[i];
        rhs[3 + i] = (wrench_ext ? wrench_ext[3 + i] : 0.0) + data->reaction0[3 + i] - g[i];
    }

    /* solve [[M E, -[h]], [[h], J]] [a; alpha] = [F; T] (spatial.h) */
    sp_composite_solve(M, S.J.h, Jsys, rhs, acc);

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
        wrench[i] = -S.w[i];                                            /* [NE6] Eq. 20 */
}

SATDYN_API void sat_composite_inertia(const sat_model *model, sat_data *data, const sat_base *base,
                                      const double q[SAT_NQ], double H[36])
{
    arm_sums S;
    double Jb[9];
    arms(model, data, base, NULL, q, NULL, NULL, DYN_INERTIA, &S);
    sp_congruence(base->R, model->base.inertia, Jb);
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
    sp_congruence(base->R, model->base.inertia, Jb);
    sp_matvec(Jb, base->w, Jw);
    for (int i = 0; i < 3; ++i) {
        P[i] = S->w[i] + model->base.mass * base->v[i];
        L[i] = S->w[3 + i] + Jw[i];       /* about the base CoM so far */
    }
    if (h_wheels != NULL) {
        double hb[3];
        sp_matvec(base->R, h_wheels, hb);
        for (int i = 0; i < 3; ++i)
            L[i] += hb[i];
    }
    /* about the inertial origin: L_O = L_rb + r_b x P */
    sp_cross(base->r, P, u);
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
            sp_cross(ax[c], d, t);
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
                sp_cross(k, f.s, t);
                for (int i = 0; i < 3; ++i) {
                    ksum[c][i] += k[i];
                    kxs[c][i] += t[i];
                }
                frame_advance(&f, r ? &model->arm_b_yaw : &model->arm_b_pitch, tr.c[SAT_NA + c], tr.s[SAT_NA + c]);
            }
        }
    }
    double mp[3], P[3];
    sp_matvec(f.R, model->monitoring_point, mp);
    for (int i = 0; i < 3; ++i) {
        P[i] = f.s[i] + mp[i];
        p[i] = base->r[i] + P[i];
    }
    memcpy(R, f.R, sizeof f.R);
    if (J != NULL) {
        for (int c = 0; c < SAT_NB; ++c) {
            double t[3];
            sp_cross(ksum[c], P, t);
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
    sp_matvec(R7, model->target_p7, t);
    for (int i = 0; i < 3; ++i)
        p[i] = p7[i] + t[i];
    sp_matmul(R7, model->target_R7, R);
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
