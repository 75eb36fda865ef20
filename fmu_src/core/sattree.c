/*
 * sattree: the general tree core. See sattree.h for the conventions; the model is
 * built by sattree_model.c.
 *
 * Every quantity is expressed in inertial axes about one point O, the base frame
 * origin at this instant (positions are taken from it, so nothing depends on how
 * far the robot is from the inertial origin). In that common frame a body's wrench,
 * momentum or inertia is summed with the others' without any transform, and the
 * recursions need no link-to-link rotation of 6-vectors:
 *
 *   - forward kinematics, link by link in its principal frame (sattree_model.c):
 *     R_i = R_p (cos q Ra + sin q Rb + Rc), p_i = p_p + R_p origin_p (+ z_i q prismatic),
 *     z_i = R_p oaxis; one cos/sin per coordinate, shared by the mimic followers
 *     with multiplier 1 and offset 0;
 *   - ST_RNEA (every joint prescribed): one outward sweep gives each body's angular
 *     velocity and acceleration and the acceleration of its frame origin at zero base
 *     acceleration (classical, 3-vectors), its inertial wrench about O
 *         f = m a_c,  n = c x f + I wd + w x I w    (c the CoM from O, I = R diag(moments) R^T)
 *     and its locked inertia about O (m, m c, I + m (|c|^2 E - c c^T)); the sums are the
 *     bias b and the composite inertia H, and H acc = W_ext - b (W_ext with the wheels'
 *     gyroscopic torque) is solved by the Schur complement of the mass block;
 *   - ST_ABA: Featherstone's articulated-body algorithm in the common frame
 *     (motion [w; v at O], force [n; f about O]): prescribed joints pass their
 *     articulated inertia through rigidly with their known qdd (a subtree without
 *     torque joints as a compact composite rigid inertia), torque joints condense
 *     it; the floating base solves IA_0 A_0 = -pA_0;
 *   - ST_CRBA: the inward sweep of composite inertias gives the reduced mass matrix
 *     of the unknowns (base acceleration, torque coordinates) directly,
 *     Mr = G^T M G with M_jk = S_j^T Ic_k S_k (k in the subtree of j), and the
 *     Newton-Euler sweep at zero unknown accelerations the bias; one Cholesky solve.
 * Spatial accelerations are those of the body point at O: the classical acceleration
 * of the base origin is a = A_0,lin + w x v.
 *
 * Pure C11 + libm. No allocation, no global or static mutable state.
 */
#include "sattree.h"

#include <math.h>
#include <string.h>

#include "spatial.h"

/* ======================================================================
 * joint values and forward kinematics
 * ====================================================================== */

typedef struct {
    double c[ST_MAX_JOINTS], s[ST_MAX_JOINTS];   /* cos, sin of every revolute joint's value */
    double qv[ST_MAX_JOINTS];                    /* every joint's value */
    /* cos, sin of each coordinate (in the struct, not local to joint_values_init: a build sized to one
     * joint would see a local array as possibly read uninitialized, -Wmaybe-uninitialized) */
    double cq[ST_MAX_JOINTS], sq[ST_MAX_JOINTS];
} joint_values;

static void joint_values_init(const st_model *m, const double *q, joint_values *jv)
{
    for (int a = 0; a < m->n_q; ++a) {
        jv->cq[a] = cos(q[a]);
        jv->sq[a] = sin(q[a]);
    }
    for (int k = 0; k < m->n_joints; ++k) {
        const st_joint *j = &m->joint[k];
        const double v = j->mult * q[j->coord] + j->offset;
        jv->qv[k] = v;
        if (j->own_trig) {
            jv->c[k] = cos(v);
            jv->s[k] = sin(v);
        } else {
            jv->c[k] = jv->cq[j->coord];
            jv->s[k] = jv->sq[j->coord];
        }
    }
}

/* link i = k + 1 from its parent: R, p (from O), z (axis, inertial) */
static inline void link_pose(const st_joint *j, const st_link_state *par, double c, double s, double qv,
                             st_link_state *out)
{
    double C[9], t[3];
    sp_matvec(par->R, j->oaxis, out->z);
    sp_matvec(par->R, j->origin_p, t);
    for (int i = 0; i < 9; ++i)
        C[i] = c * j->Ra[i] + s * j->Rb[i] + j->Rc[i];
    sp_matmul(par->R, C, out->R);
    if (j->type == ST_REVOLUTE) {
        for (int i = 0; i < 3; ++i)
            out->p[i] = par->p[i] + t[i];
    } else {
        for (int i = 0; i < 3; ++i)
            out->p[i] = par->p[i] + t[i] + qv * out->z[i];
    }
}

static void base_pose(const st_model *m, const st_base *b, st_link_state *l0)
{
    sp_matmul(b->R, m->principal[0], l0->R);
    memset(l0->p, 0, sizeof l0->p);
}

/* every link's pose (data->link[i].R, .p, .z, and .c: its CoM from O) */
static void kinematics(const st_model *m, st_data *d, const st_base *b, const joint_values *jv)
{
    st_link_state *L = d->link;
    base_pose(m, b, &L[0]);
    for (int k = 0; k < m->n_joints; ++k) {
        const st_joint *j = &m->joint[k];
        link_pose(j, &L[j->parent], jv->c[k], jv->s[k], jv->qv[k], &L[k + 1]);
    }
    for (int i = 0; i < m->n_links; ++i) {
        double t[3];
        sp_matvec(L[i].R, m->body[i].com, t);
        for (int r = 0; r < 3; ++r)
            L[i].c[r] = L[i].p[r] + t[r];
    }
}

/* ======================================================================
 * rigid bodies about O
 * ====================================================================== */

/* A body set about O, inertial axes: mass, first moment h = m c, inertia about O. */
typedef struct {
    double m, h[3], J[9];
} rigid_at;

/* body i about O: I = R I_c R^T (returned in Ic, about the CoM) and its rigid_at */
static inline void body_at(const st_rigid *b, const st_link_state *l, double Ic[9], rigid_at *out)
{
    sp_diag_congruence(l->R, b->moments, Ic);
    out->m = b->mass;
    for (int i = 0; i < 3; ++i)
        out->h[i] = b->mass * l->c[i];
    memcpy(out->J, Ic, 9 * sizeof(double));
    sp_parallel_axis(out->J, b->mass, l->c);
}

static inline void rigid_add(rigid_at *acc, const rigid_at *x)
{
    acc->m += x->m;
    for (int i = 0; i < 3; ++i)
        acc->h[i] += x->h[i];
    for (int i = 0; i < 9; ++i)
        acc->J[i] += x->J[i];
}

/* H = [[m E, -[h]], [[h], J]]: maps [a; alpha] (classical, of O) to [F; T] (about O) */
static void H_from_rigid(const rigid_at *r, double H[36])
{
    double S[9];
    memset(H, 0, 36 * sizeof(double));
    sp_skew(r->h, S);
    for (int i = 0; i < 3; ++i) {
        H[6 * i + i] = r->m;
        for (int j = 0; j < 3; ++j) {
            H[6 * (3 + i) + 3 + j] = r->J[3 * i + j];
            H[6 * (3 + i) + j] = S[3 * i + j];
            H[6 * i + 3 + j] = -S[3 * i + j];
        }
    }
}

/* spatial inertia (motion [w; v] -> force [n; f]): [[J, [h]], [[h]^T, m E]] */
static void spatial_from_rigid(const rigid_at *r, double I[36])
{
    double S[9];
    memset(I, 0, 36 * sizeof(double));
    sp_skew(r->h, S);
    for (int i = 0; i < 3; ++i) {
        I[6 * (3 + i) + 3 + i] = r->m;
        for (int j = 0; j < 3; ++j) {
            I[6 * i + j] = r->J[3 * i + j];
            I[6 * i + 3 + j] = S[3 * i + j];
            I[6 * (3 + i) + j] = S[3 * j + i];
        }
    }
}

/* force = I V for a rigid_at: n = J w + h x v, f = m v - h x w */
static inline void rigid_apply(const rigid_at *r, const double V[6], double F[6])
{
    double Jw[3], hv[3], hw[3];
    sp_symvec(r->J, V, Jw);
    sp_cross(r->h, V + 3, hv);
    sp_cross(r->h, V, hw);
    for (int i = 0; i < 3; ++i) {
        F[i] = Jw[i] + hv[i];
        F[3 + i] = r->m * V[3 + i] - hw[i];
    }
}

/* ======================================================================
 * spatial algebra in the common frame
 * ====================================================================== */

/* crm(V) X: [w x x_w; v x x_w + w x x_v] (the derivative of a motion vector fixed in a body of velocity V) */
static inline void crm(const double V[6], const double X[6], double out[6])
{
    double a[3], b[3], c[3];
    sp_cross(V, X, a);
    sp_cross(V + 3, X, b);
    sp_cross(V, X + 3, c);
    for (int i = 0; i < 3; ++i) {
        out[i] = a[i];
        out[3 + i] = b[i] + c[i];
    }
}

/* crf(V) F: [w x n + v x f; w x f] */
static inline void crf(const double V[6], const double F[6], double out[6])
{
    double a[3], b[3], c[3];
    sp_cross(V, F, a);
    sp_cross(V + 3, F + 3, b);
    sp_cross(V, F + 3, c);
    for (int i = 0; i < 3; ++i) {
        out[i] = a[i] + b[i];
        out[3 + i] = c[i];
    }
}

static inline void mat6_vec(const double M[36], const double x[6], double out[6])
{
    for (int i = 0; i < 6; ++i)
        out[i] = sp_dot(M + 6 * i, x, 6);
}

/* motion subspace of joint k (link i = k + 1), [w; v at O] per unit rate */
static inline void joint_subspace(const st_joint *j, const st_link_state *l, double S[6])
{
    if (j->type == ST_REVOLUTE) {
        memcpy(S, l->z, 3 * sizeof(double));
        sp_cross(l->p, l->z, S + 3);
    } else {
        memset(S, 0, 3 * sizeof(double));
        memcpy(S + 3, l->z, 3 * sizeof(double));
    }
}

/* ======================================================================
 * forward dynamics
 * ====================================================================== */

/* the inputs of one call */
typedef struct {
    const st_base *base;
    const double *qd, *u, *wext, *hw;
    double hb[3];       /* R h_wheels, inertial */
} fd_in;

/* every joint's rate and acceleration (prescribed: u; torque: qdd of the coordinates, NULL = 0) */
static inline double joint_rate(const st_model *m, int k, const double *x)
{
    return x == NULL ? 0.0 : m->joint[k].mult * x[m->joint[k].coord];
}

/* [F; T] <-> spatial force [n; f] */
static inline void wrench_to_spatial(const double W[6], double F[6])
{
    for (int i = 0; i < 3; ++i) {
        F[i] = W[3 + i];
        F[3 + i] = W[i];
    }
}

/* the joints' wrench on the base, [F; T] about O: the base's own balance at its spatial acceleration A0,
 * I_0 A_0 + crf(V_0) I_0 V_0 + [w x R h; 0] - W_ext */
static void base_reaction(const st_model *m, const st_data *d, const fd_in *in, const double A0[6], double out[6])
{
    rigid_at b0;
    double Ic[9], V0[6], IV[6], g[6], IA[6], Fs[6];
    body_at(&m->body[0], &d->link[0], Ic, &b0);
    memcpy(V0, in->base->w, 3 * sizeof(double));
    memcpy(V0 + 3, in->base->v, 3 * sizeof(double));
    rigid_apply(&b0, V0, IV);
    crf(V0, IV, g);
    rigid_apply(&b0, A0, IA);
    for (int i = 0; i < 6; ++i)
        Fs[i] = IA[i] + g[i];
    double wh[3];
    sp_cross(in->base->w, in->hb, wh);
    for (int i = 0; i < 3; ++i) {
        out[i] = Fs[3 + i] - (in->wext ? in->wext[i] : 0.0);
        out[3 + i] = Fs[i] + wh[i] - (in->wext ? in->wext[3 + i] : 0.0);
    }
}

/* classical [a; alpha] of the base origin from its spatial acceleration A0 = [alpha; a - w x v] */
static void acc_from_spatial(const st_base *b, const double A0[6], double acc[6])
{
    double wv[3];
    sp_cross(b->w, b->v, wv);
    for (int i = 0; i < 3; ++i) {
        acc[i] = A0[3 + i] + wv[i];
        acc[3 + i] = A0[i];
    }
}

static void spatial_from_acc(const st_base *b, const double acc[6], double A0[6])
{
    double wv[3];
    sp_cross(b->w, b->v, wv);
    for (int i = 0; i < 3; ++i) {
        A0[i] = acc[3 + i];
        A0[3 + i] = acc[i] - wv[i];
    }
}

/* --- ST_RNEA: one sweep, classical 3-vectors, zero base acceleration */
static void fd_rnea(const st_model *m, st_data *d, const joint_values *jv, const fd_in *in, double acc[6])
{
    st_link_state *L = d->link;
    const st_base *b = in->base;
    double bias[6] = {0, 0, 0, 0, 0, 0};        /* [f; n about O] of every body at zero base acceleration */
    rigid_at sys = {0, {0, 0, 0}, {0, 0, 0, 0, 0, 0, 0, 0, 0}};   /* locked inertia about O */
    base_pose(m, b, &L[0]);
    memcpy(L[0].w, b->w, sizeof L[0].w);
    memset(L[0].wd, 0, sizeof L[0].wd);
    memset(L[0].a, 0, sizeof L[0].a);
    for (int i = 0; i < m->n_links; ++i) {
        st_link_state *l = &L[i];
        if (i > 0) {
            const int k = i - 1;
            const st_joint *j = &m->joint[k];
            const st_link_state *par = &L[j->parent];
            link_pose(j, par, jv->c[k], jv->s[k], jv->qv[k], l);
            const double qd = joint_rate(m, k, in->qd), qdd = joint_rate(m, k, in->u);
            double dp[3], t[3], e[3], zq[3], wz[3];
            for (int r = 0; r < 3; ++r) {
                dp[r] = l->p[r] - par->p[r];
                zq[r] = l->z[r] * qd;
            }
            sp_cross(par->w, zq, wz);
            sp_cross(par->wd, dp, t);
            sp_cross(par->w, dp, e);
            double ee[3];
            sp_cross(par->w, e, ee);
            for (int r = 0; r < 3; ++r)
                l->a[r] = par->a[r] + t[r] + ee[r];
            if (j->type == ST_REVOLUTE) {
                for (int r = 0; r < 3; ++r) {
                    l->w[r] = par->w[r] + zq[r];
                    l->wd[r] = par->wd[r] + l->z[r] * qdd + wz[r];
                }
            } else {
                for (int r = 0; r < 3; ++r) {
                    l->w[r] = par->w[r];
                    l->wd[r] = par->wd[r];
                    l->a[r] += l->z[r] * qdd + 2.0 * wz[r];
                }
            }
        }
        /* body i: CoM, inertia, wrench about O */
        const st_rigid *B = &m->body[i];
        double rc[3], Ic[9];
        sp_matvec(l->R, B->com, rc);
        for (int r = 0; r < 3; ++r)
            l->c[r] = l->p[r] + rc[r];
        sp_diag_congruence(l->R, B->moments, Ic);
        double t[3], e[3], ac[3], f[3], Iw[3], Iwd[3], g[3], n[3];
        sp_cross(l->w, rc, t);
        sp_cross(l->w, t, e);
        sp_cross(l->wd, rc, t);
        for (int r = 0; r < 3; ++r) {
            ac[r] = l->a[r] + t[r] + e[r];
            f[r] = B->mass * ac[r];
        }
        sp_symvec(Ic, l->w, Iw);
        sp_symvec(Ic, l->wd, Iwd);
        sp_cross(l->w, Iw, g);
        sp_cross(l->c, f, n);
        for (int r = 0; r < 3; ++r) {
            bias[r] += f[r];
            bias[3 + r] += n[r] + Iwd[r] + g[r];
        }
        sys.m += B->mass;
        for (int r = 0; r < 3; ++r)
            sys.h[r] += B->mass * l->c[r];
        for (int r = 0; r < 9; ++r)
            sys.J[r] += Ic[r];
        sp_parallel_axis(sys.J, B->mass, l->c);
    }
    H_from_rigid(&sys, d->H);
    double wh[3], rhs[6], A0[6];
    sp_cross(b->w, in->hb, wh);
    for (int r = 0; r < 3; ++r) {
        rhs[r] = (in->wext ? in->wext[r] : 0.0) - bias[r];
        rhs[3 + r] = (in->wext ? in->wext[3 + r] : 0.0) - bias[3 + r] - wh[r];
    }
    sp_composite_solve(sys.m, sys.h, sys.J, rhs, acc);
    spatial_from_acc(b, acc, A0);
    base_reaction(m, d, in, A0, d->reaction);
}

/* the spatial velocities V_i, subspaces S_i and bias accelerations (c_i in A) of every link; the poses first */
static void velocities(const st_model *m, st_data *d, const joint_values *jv, const fd_in *in)
{
    st_link_state *L = d->link;
    kinematics(m, d, in->base, jv);
    memcpy(d->V[0], in->base->w, 3 * sizeof(double));
    memcpy(d->V[0] + 3, in->base->v, 3 * sizeof(double));
    for (int k = 0; k < m->n_joints; ++k) {
        const int i = k + 1, p = m->joint[k].parent;
        const double qd = joint_rate(m, k, in->qd);
        joint_subspace(&m->joint[k], &L[i], d->S[i]);
        double Sq[6];
        for (int r = 0; r < 6; ++r) {
            Sq[r] = d->S[i][r] * qd;
            d->V[i][r] = d->V[p][r] + Sq[r];
        }
        crm(d->V[i], Sq, d->A[i]);          /* c_i = V_i x S_i qd */
    }
}

/* the rigid inertia of every body about O (bodies[i]) */
static void bodies_at(const st_model *m, const st_data *d, rigid_at *bodies)
{
    for (int i = 0; i < m->n_links; ++i) {
        double Ic[9];
        body_at(&m->body[i], &d->link[i], Ic, &bodies[i]);
    }
}

static void wheel_and_ext(const fd_in *in, double F[6])
{
    /* [w x R h; 0] - W_ext as a spatial force, added to the base's bias */
    double wh[3], We[6] = {0, 0, 0, 0, 0, 0};
    sp_cross(in->base->w, in->hb, wh);
    if (in->wext)
        wrench_to_spatial(in->wext, We);
    for (int r = 0; r < 3; ++r) {
        F[r] += wh[r] - We[r];
        F[3 + r] -= We[3 + r];
    }
}

static void composite_H(const st_model *m, st_data *d, const rigid_at *bodies)
{
    rigid_at sys = {0, {0, 0, 0}, {0, 0, 0, 0, 0, 0, 0, 0, 0}};
    for (int i = 0; i < m->n_links; ++i)
        rigid_add(&sys, &bodies[i]);
    H_from_rigid(&sys, d->H);
}

/* --- ST_ABA. A link whose subtree has no torque joint moves rigidly with its parent (known joint
 * accelerations): its articulated inertia is its composite rigid inertia, kept in the compact rigid_at form
 * (Ic) until it joins a subtree with a torque joint, whose articulated inertia is a full 6x6 (IA). */
static void fd_aba(const st_model *m, st_data *d, const joint_values *jv, const fd_in *in, double acc[6], double *qdd)
{
    rigid_at bodies[ST_MAX_LINKS], Ic[ST_MAX_LINKS];
    velocities(m, d, jv, in);
    bodies_at(m, d, bodies);
    for (int i = 0; i < m->n_links; ++i) {
        double IV[6];
        if (m->subtree_torque[i])
            spatial_from_rigid(&bodies[i], d->IA[i]);
        else
            Ic[i] = bodies[i];
        rigid_apply(&bodies[i], d->V[i], IV);
        crf(d->V[i], IV, d->F[i]);           /* pA_i */
    }
    wheel_and_ext(in, d->F[0]);
    for (int k = m->n_joints - 1; k >= 0; --k) {
        const int i = k + 1, p = m->joint[k].parent;
        const st_joint *j = &m->joint[k];
        const double *S = d->S[i];
        double *IA = d->IA[i], *pA = d->F[i];
        double pa[6], t[6];
        if (!m->subtree_torque[i]) {            /* prescribed, rigid below: pa = pA + Ic (c + S qdd) */
            const double x = joint_rate(m, k, in->u);
            double ci[6];
            for (int r = 0; r < 6; ++r)
                ci[r] = d->A[i][r] + S[r] * x;
            rigid_apply(&Ic[i], ci, t);
            for (int r = 0; r < 6; ++r)
                d->F[p][r] += pA[r] + t[r];
            if (m->subtree_torque[p]) {
                double I6[36];
                spatial_from_rigid(&Ic[i], I6);
                for (int r = 0; r < 36; ++r)
                    d->IA[p][r] += I6[r];
            } else {
                rigid_add(&Ic[p], &Ic[i]);
            }
            continue;
        }
        if (m->coord_mode[j->coord] == ST_TORQUE) {
            double *U = d->U[i];
            mat6_vec(IA, S, U);
            const double D = sp_dot(S, U, 6);
            d->Dinv[i] = 1.0 / D;
            d->uu[i] = in->u[j->coord] - sp_dot(S, pA, 6);
            for (int r = 0; r < 6; ++r)
                for (int c = 0; c < 6; ++c)
                    IA[6 * r + c] -= U[r] * U[c] * d->Dinv[i];
            mat6_vec(IA, d->A[i], t);
            for (int r = 0; r < 6; ++r)
                pa[r] = pA[r] + t[r] + U[r] * d->uu[i] * d->Dinv[i];
        } else {
            const double x = joint_rate(m, k, in->u);
            double ci[6];
            for (int r = 0; r < 6; ++r)
                ci[r] = d->A[i][r] + S[r] * x;
            mat6_vec(IA, ci, t);
            for (int r = 0; r < 6; ++r)
                pa[r] = pA[r] + t[r];
        }
        for (int r = 0; r < 36; ++r)
            d->IA[p][r] += IA[r];
        for (int r = 0; r < 6; ++r)
            d->F[p][r] += pa[r];
    }
    if (!m->subtree_torque[0])
        spatial_from_rigid(&Ic[0], d->IA[0]);
    /* floating base: IA_0 A_0 = -pA_0 */
    double M0[36], A0[6];
    memcpy(M0, d->IA[0], sizeof M0);
    for (int r = 0; r < 6; ++r)
        A0[r] = -d->F[0][r];
    sp_cholesky_solve(M0, 6, A0);
    memcpy(d->A[0], A0, sizeof A0);
    for (int a = 0; a < m->n_q; ++a)
        if (m->coord_mode[a] == ST_PRESCRIBED)
            qdd[a] = in->u[a];
    for (int k = 0; k < m->n_joints; ++k) {
        const int i = k + 1, p = m->joint[k].parent;
        const st_joint *j = &m->joint[k];
        double Ap[6];
        for (int r = 0; r < 6; ++r)
            Ap[r] = d->A[p][r] + d->A[i][r];
        double x;
        if (m->coord_mode[j->coord] == ST_TORQUE) {
            x = (d->uu[i] - sp_dot(d->U[i], Ap, 6)) * d->Dinv[i];
            qdd[j->coord] = x;      /* no mimic followers of a torque joint here */
        } else {
            x = joint_rate(m, k, in->u);
        }
        for (int r = 0; r < 6; ++r)
            d->A[i][r] = Ap[r] + d->S[i][r] * x;
    }
    acc_from_spatial(in->base, A0, acc);
    composite_H(m, d, bodies);
    base_reaction(m, d, in, A0, d->reaction);
}

/* --- ST_CRBA */
static void fd_crba(const st_model *m, st_data *d, const joint_values *jv, const fd_in *in, double acc[6], double *qdd)
{
    rigid_at bodies[ST_MAX_LINKS], Ic[ST_MAX_LINKS];
    velocities(m, d, jv, in);
    bodies_at(m, d, bodies);
    /* unknowns: [A_0 (6); torque coordinates] */
    int n = 6;
    for (int a = 0; a < m->n_q; ++a)
        d->unknown[a] = m->coord_mode[a] == ST_TORQUE ? n++ : -1;
    /* bias: Newton-Euler with A_0 = 0, torque qdd = 0, prescribed qdd = u */
    memset(d->A[0], 0, 6 * sizeof(double));
    for (int k = 0; k < m->n_joints; ++k) {
        const int i = k + 1, p = m->joint[k].parent;
        const int a = m->joint[k].coord;
        const double x = m->coord_mode[a] == ST_TORQUE ? 0.0 : joint_rate(m, k, in->u);
        for (int r = 0; r < 6; ++r)
            d->A[i][r] = d->A[p][r] + d->A[i][r] + d->S[i][r] * x;   /* A[i] held c_i */
    }
    for (int i = 0; i < m->n_links; ++i) {
        double IV[6], IA[6], g[6];
        rigid_apply(&bodies[i], d->V[i], IV);
        crf(d->V[i], IV, g);
        rigid_apply(&bodies[i], d->A[i], IA);
        for (int r = 0; r < 6; ++r)
            d->F[i][r] = IA[r] + g[r];
        Ic[i] = bodies[i];
    }
    wheel_and_ext(in, d->F[0]);
    for (int k = m->n_joints - 1; k >= 0; --k) {
        const int i = k + 1, p = m->joint[k].parent;
        for (int r = 0; r < 6; ++r)
            d->F[p][r] += d->F[i][r];
        rigid_add(&Ic[p], &Ic[i]);
    }
    /* reduced mass matrix and right-hand side */
    double *M = d->M, *rhs = d->rhs;
    memset(M, 0, (size_t)n * (size_t)n * sizeof(double));
    {
        double I0[36];
        spatial_from_rigid(&Ic[0], I0);
        for (int r = 0; r < 6; ++r)
            for (int c = 0; c < 6; ++c)
                M[n * r + c] = I0[6 * r + c];
    }
    for (int r = 0; r < 6; ++r)
        rhs[r] = -d->F[0][r];
    for (int a = 6; a < n; ++a)
        rhs[a] = 0.0;
    for (int a = 0; a < m->n_q; ++a)
        if (d->unknown[a] >= 0)
            rhs[d->unknown[a]] = in->u[a];
    for (int k = 0; k < m->n_joints; ++k) {
        const st_joint *jk = &m->joint[k];
        const int rk = d->unknown[jk->coord];
        if (rk < 0)
            continue;
        const int i = k + 1;
        double Fk[6];
        rigid_apply(&Ic[i], d->S[i], Fk);
        rhs[rk] -= jk->mult * sp_dot(d->S[i], d->F[i], 6);
        for (int r = 0; r < 6; ++r) {          /* base block */
            M[n * r + rk] += jk->mult * Fk[r];
            M[n * rk + r] += jk->mult * Fk[r];
        }
        /* k and its ancestors j: M_jk = S_j^T Ic_k S_k */
        for (int j = k; j >= 0; j = m->joint[j].parent - 1) {
            const st_joint *jj = &m->joint[j];
            const int rj = d->unknown[jj->coord];
            if (rj >= 0) {
                const double x = jj->mult * jk->mult * sp_dot(d->S[j + 1], Fk, 6);
                M[n * rj + rk] += x;
                if (j != k)
                    M[n * rk + rj] += x;
            }
            if (jj->parent == 0)
                break;
        }
    }
    sp_cholesky_solve(M, n, rhs);
    double A0[6];
    memcpy(A0, rhs, sizeof A0);
    for (int a = 0; a < m->n_q; ++a)
        qdd[a] = d->unknown[a] >= 0 ? rhs[d->unknown[a]] : in->u[a];
    acc_from_spatial(in->base, A0, acc);
    composite_H(m, d, bodies);
    base_reaction(m, d, in, A0, d->reaction);
}

SATTREE_API int st_forward_dynamics_method(const st_model *model, st_data *data, const st_base *base,
                                           const double *q, const double *qd, const double *u,
                                           const double wrench_ext[6], const double h_wheels[3], double acc[6],
                                           double *qdd, int method)
{
    if (method == ST_AUTO)
        method = model->n_torque == 0 ? ST_RNEA : (model->crba_only ? ST_CRBA : ST_ABA);
    if ((method == ST_RNEA && model->n_torque > 0) || (method == ST_ABA && model->crba_only) ||
        (method != ST_RNEA && method != ST_ABA && method != ST_CRBA))
        return 1;
    joint_values jv;
    joint_values_init(model, q, &jv);
    fd_in in = {base, qd, u, wrench_ext, h_wheels, {0, 0, 0}};
    if (h_wheels != NULL)
        sp_matvec(base->R, h_wheels, in.hb);
    if (method == ST_RNEA) {
        fd_rnea(model, data, &jv, &in, acc);
        for (int a = 0; a < model->n_q; ++a)
            qdd[a] = u[a];
    } else if (method == ST_ABA) {
        fd_aba(model, data, &jv, &in, acc, qdd);
    } else {
        fd_crba(model, data, &jv, &in, acc, qdd);
    }
    return 0;
}

SATTREE_API void st_forward_dynamics(const st_model *model, st_data *data, const st_base *base, const double *q,
                                     const double *qd, const double *u, const double wrench_ext[6],
                                     const double h_wheels[3], double acc[6], double *qdd)
{
    (void)st_forward_dynamics_method(model, data, base, q, qd, u, wrench_ext, h_wheels, acc, qdd, ST_AUTO);
}

SATTREE_API const double *st_data_reaction(const st_data *data) { return data->reaction; }
SATTREE_API const double *st_data_H(const st_data *data) { return data->H; }

SATTREE_API void st_reaction_wrench(const st_model *model, st_data *data, const st_base *base, const double acc[6],
                                    const double *q, const double *qd, const double *qdd, double wrench[6])
{
    /* The Newton-Euler sweep of every joint on its acceleration qdd (whatever its mode) gives the joints'
     * wrench W at the base acceleration acc* it solves for; W is affine in the base acceleration, W(a) =
     * W(acc*) + (H - H_b)(acc* - a), H the locked inertia of the whole robot about O and H_b the base's. */
    joint_values jv;
    joint_values_init(model, q, &jv);
    fd_in in = {base, qd, qdd, NULL, NULL, {0, 0, 0}};
    double acc_star[6], Hb[36], Ic[9], d[6];
    fd_rnea(model, data, &jv, &in, acc_star);
    rigid_at b0;
    body_at(&model->body[0], &data->link[0], Ic, &b0);
    H_from_rigid(&b0, Hb);
    for (int i = 0; i < 6; ++i)
        d[i] = acc_star[i] - (acc != NULL ? acc[i] : 0.0);
    for (int i = 0; i < 6; ++i) {
        double s = data->reaction[i];
        for (int j = 0; j < 6; ++j)
            s += (data->H[6 * i + j] - Hb[6 * i + j]) * d[j];
        wrench[i] = s;
    }
}

/* ======================================================================
 * momentum, centre of mass, frames
 * ====================================================================== */

SATTREE_API void st_momentum(const st_model *model, st_data *data, const st_base *base, const double *q,
                             const double *qd, const double h_wheels[3], double P[3], double L[3])
{
    joint_values jv;
    joint_values_init(model, q, &jv);
    fd_in in = {base, qd, NULL, NULL, h_wheels, {0, 0, 0}};
    velocities(model, data, &jv, &in);
    double Htot[6] = {0, 0, 0, 0, 0, 0};    /* [L about O; P] */
    for (int i = 0; i < model->n_links; ++i) {
        rigid_at b;
        double Ic[9], h[6];
        body_at(&model->body[i], &data->link[i], Ic, &b);
        rigid_apply(&b, data->V[i], h);
        for (int r = 0; r < 6; ++r)
            Htot[r] += h[r];
    }
    double u[3], hb[3] = {0, 0, 0};
    if (h_wheels != NULL)
        sp_matvec(base->R, h_wheels, hb);
    sp_cross(base->r, Htot + 3, u);          /* about the inertial origin: L_0 = L_O + r x P */
    for (int r = 0; r < 3; ++r) {
        P[r] = Htot[3 + r];
        L[r] = Htot[r] + hb[r] + u[r];
    }
}

/* the system CoM from the links' CoMs of the last kinematics */
static void com_of_links(const st_model *model, const st_data *data, const st_base *base, double com[3])
{
    double h[3] = {0, 0, 0};
    for (int i = 0; i < model->n_links; ++i)
        for (int r = 0; r < 3; ++r)
            h[r] += model->body[i].mass * data->link[i].c[r];
    for (int r = 0; r < 3; ++r)
        com[r] = base->r[r] + h[r] / model->total_mass;
}

SATTREE_API void st_center_of_mass(const st_model *model, st_data *data, const st_base *base, const double *q,
                                   double com[3])
{
    joint_values jv;
    joint_values_init(model, q, &jv);
    kinematics(model, data, base, &jv);
    com_of_links(model, data, base, com);
}

/* a valid frame's pose from its link's pose in data->link */
static void frame_of_link(const st_model *model, const st_data *data, const st_base *base, int frame, double p[3],
                          double R[9])
{
    const st_frame_params *fr = frame >= model->n_links ? &model->frame[frame - model->n_links] : NULL;
    const int link = fr ? fr->link : frame;
    const st_link_state *L = &data->link[link];
    double t[3];
    if (fr) {
        sp_matvec(L->R, fr->p, t);
        sp_matmul(L->R, fr->R, R);
    } else {
        memset(t, 0, sizeof t);
        sp_matmul_bt(L->R, model->principal[link], R);     /* principal frame -> link frame */
    }
    for (int r = 0; r < 3; ++r)
        p[r] = base->r[r] + L->p[r] + t[r];
}

/* The poses along the chain from the base to a frame's link (data->link[i] of the chain's links; chain[0 .. n-1]
 * from the link down to the base's child) and the frame's pose p, R; 1 for a bad frame index. */
static int frame_walk(const st_model *model, st_data *data, const st_base *base, const double *q, int frame,
                      int chain[ST_MAX_LINKS], int *n_chain, double p[3], double R[9])
{
    if (frame < 0 || frame >= model->n_links + model->n_frames)
        return 1;
    const int link = frame >= model->n_links ? model->frame[frame - model->n_links].link : frame;
    int n = 0;
    for (int i = link; i > 0; i = model->joint[i - 1].parent)
        chain[n++] = i;
    *n_chain = n;
    st_link_state *L = data->link;
    base_pose(model, base, &L[0]);
    for (int c = n - 1; c >= 0; --c) {
        const int i = chain[c], k = i - 1;
        const st_joint *j = &model->joint[k];
        const double v = j->mult * q[j->coord] + j->offset;
        link_pose(j, &L[j->parent], cos(v), sin(v), v, &L[i]);
    }
    frame_of_link(model, data, base, frame, p, R);
    return 0;
}

SATTREE_API int st_frame_pose(const st_model *model, st_data *data, const st_base *base, const double *q,
                              int frame, double p[3], double R[9])
{
    int chain[ST_MAX_LINKS], n;
    return frame_walk(model, data, base, q, frame, chain, &n, p, R);
}

SATTREE_API int st_outputs(const st_model *model, st_data *data, const st_base *base, const double *q,
                           const double *qd, const double h_wheels[3], double P[3], double L[3], double com[3],
                           int n_frames, const int *frames, double *p, double *R)
{
    for (int f = 0; f < n_frames; ++f)
        if (frames[f] < 0 || frames[f] >= model->n_links + model->n_frames)
            return 1;
    st_momentum(model, data, base, q, qd, h_wheels, P, L);   /* its kinematics leave every link's pose */
    com_of_links(model, data, base, com);
    for (int f = 0; f < n_frames; ++f)
        frame_of_link(model, data, base, frames[f], p + 3 * f, R + 9 * f);
    return 0;
}

SATTREE_API int st_frame_jacobian(const st_model *model, st_data *data, const st_base *base, const double *q,
                                  int frame, double p[3], double R[9], double *J)
{
    int chain[ST_MAX_LINKS], n;
    if (frame_walk(model, data, base, q, frame, chain, &n, p, R) != 0)
        return 1;
    const int nq = model->n_q;
    memset(J, 0, 6 * (size_t)nq * sizeof(double));
    for (int c = 0; c < n; ++c) {
        const int i = chain[c];
        const st_joint *j = &model->joint[i - 1];
        const double *z = data->link[i].z;
        double lin[3], ang[3] = {0.0, 0.0, 0.0};
        if (j->type == ST_REVOLUTE) {   /* about the axis through the joint (= link i) origin */
            double d[3];
            for (int r = 0; r < 3; ++r) {
                d[r] = p[r] - base->r[r] - data->link[i].p[r];
                ang[r] = z[r];
            }
            sp_cross(z, d, lin);
        } else {
            memcpy(lin, z, sizeof lin);
        }
        for (int r = 0; r < 3; ++r) {   /* a mimic joint's column adds to its coordinate's, times its multiplier */
            J[r * nq + j->coord] += j->mult * lin[r];
            J[(3 + r) * nq + j->coord] += j->mult * ang[r];
        }
    }
    return 0;
}
