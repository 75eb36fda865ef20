/*
 * treectl: the FF+PD base controller of any tree robot. See treectl.h for what it computes; the
 * shared law pieces are ctl_law.h's (also satctl's), the dynamics sattree's.
 *
 * Pure C11 + libm. No allocation, no global or static mutable state.
 */
#include "treectl.h"

#include <math.h>
#include <string.h>

#include "core_msg.h"
#include "ctl_law.h"
#include "spatial.h"

TREECTL_API size_t tc_model_size(void) { return sizeof(tc_model); }
TREECTL_API size_t tc_data_size(void) { return sizeof(tc_data); }
TREECTL_API size_t tc_trajectory_size(void) { return sizeof(tc_trajectory); }
TREECTL_API size_t tc_actuators_size(void) { return sizeof(tc_actuators); }
TREECTL_API size_t tc_settings_size(void) { return sizeof(tc_settings); }
TREECTL_API size_t tc_outputs_size(void) { return sizeof(tc_outputs); }

TREECTL_API int tc_n_q(const tc_model *model) { return model->n_q; }

/* ======================================================================
 * trajectory
 * ====================================================================== */

/* The clamped cubic spline of coordinate c (end rates zero): its second derivatives at the samples,
 * by the tridiagonal (Thomas) solve of the continuity of the rate. */
static void tc_spline_init(tc_model *m, int c)
{
    const tc_trajectory *tr = &m->traj;
    const int n = tr->n_knots;
    double cp[TC_MAX_KNOTS], dp[TC_MAX_KNOTS];
    if (n < 2 || n > TC_MAX_KNOTS)
        return;   /* tc_init has refused it */
    for (int i = 0; i < n; ++i) {
        /* row i: lo m_{i-1} + di m_i + up m_{i+1} = rhs */
        const double hl = i > 0 ? tr->t[i] - tr->t[i - 1] : 0.0;
        const double hr = i < n - 1 ? tr->t[i + 1] - tr->t[i] : 0.0;
        const double sl = i > 0 ? (tr->q[i][c] - tr->q[i - 1][c]) / hl : 0.0;   /* end rate 0 */
        const double sr = i < n - 1 ? (tr->q[i + 1][c] - tr->q[i][c]) / hr : 0.0;
        const double lo = hl, di = 2.0 * (hl + hr), up = hr, rhs = 6.0 * (sr - sl);
        const double den = di - (i > 0 ? lo * cp[i - 1] : 0.0);
        cp[i] = up / den;
        dp[i] = (rhs - (i > 0 ? lo * dp[i - 1] : 0.0)) / den;
    }
    m->m2[n - 1][c] = dp[n - 1];
    for (int i = n - 2; i >= 0; --i)
        m->m2[i][c] = dp[i] - cp[i] * m->m2[i + 1][c];
}

TREECTL_API void tc_trajectory_at(const tc_model *model, double t, double *q, double *qd, double *qdd)
{
    const tc_trajectory *tr = &model->traj;
    const int nq = model->n_q;
    if (tr->kind == TC_QUINTIC) {
        double s[3];
        ctl_quintic((t - tr->t0) / tr->T, s);
        for (int c = 0; c < nq; ++c) {
            const double dq = tr->qf[c] - tr->q0[c];
            q[c] = tr->q0[c] + dq * s[0];
            qd[c] = dq * s[1] / tr->T;
            qdd[c] = dq * s[2] / (tr->T * tr->T);
        }
        return;
    }
    const int n = tr->n_knots;
    if (!(t > tr->t[0]) || t >= tr->t[n - 1]) {   /* outside (or NaN): hold the end sample at rest */
        const int k = t >= tr->t[n - 1] ? n - 1 : 0;
        for (int c = 0; c < nq; ++c) {
            q[c] = tr->q[k][c];
            qd[c] = qdd[c] = 0.0;
        }
        return;
    }
    int lo = 0, hi = n - 1;   /* t[lo] < t < t[hi] ... bisection to one interval */
    while (hi - lo > 1) {
        const int mid = (lo + hi) / 2;
        if (tr->t[mid] <= t)
            lo = mid;
        else
            hi = mid;
    }
    const double h = tr->t[hi] - tr->t[lo];
    const double a = (tr->t[hi] - t) / h, b = (t - tr->t[lo]) / h;
    for (int c = 0; c < nq; ++c) {
        const double y0 = tr->q[lo][c], y1 = tr->q[hi][c], m0 = model->m2[lo][c], m1 = model->m2[hi][c];
        q[c] = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        qd[c] = (y1 - y0) / h - (3.0 * a * a - 1.0) * h * m0 / 6.0 + (3.0 * b * b - 1.0) * h * m1 / 6.0;
        qdd[c] = a * m0 + b * m1;
    }
}

/* ======================================================================
 * model
 * ====================================================================== */

static int tc_finite(const double *x, int n)
{
    for (int i = 0; i < n; ++i)
        if (!isfinite(x[i]))
            return 0;
    return 1;
}

static int tc_check(core_msgbuf *mb, const tc_actuators *act, const tc_trajectory *tr, const tc_settings *s, int nq)
{
    if (s->method != TC_FF_PD && s->method != TC_PD)
        return core_fail(mb, "method = %d: unknown control law; choose 1 (FF+PD) or 2 (PD)", (int)s->method);
    const struct { const char *name; double v; } pos[] = {
        {"gain.pos.kp_bar", s->kp_bar_p}, {"gain.pos.kd_bar", s->kd_bar_p}, {"gain.att.kp_bar", s->kp_bar_o},
        {"gain.att.kd_bar", s->kd_bar_o}, {"ff.limit_F", s->ff_limit_F}, {"ff.limit_T", s->ff_limit_T}};
    for (size_t i = 0; i < sizeof pos / sizeof pos[0]; ++i)
        if (!(isfinite(pos[i].v) && pos[i].v >= 0.0))
            return core_fail(mb, "%s = %.17g: must be finite and >= 0", pos[i].name, pos[i].v);
    if (!tc_finite(s->base_des_r, 3) || !tc_finite(s->base_des_euler, 3))
        return core_fail(mb, "base_des.r / base_des.euler: must be finite");
    for (int c = 0; c < nq; ++c)
        if (!(isfinite(s->kp_joint[c]) && s->kp_joint[c] >= 0.0 && isfinite(s->kd_joint[c]) && s->kd_joint[c] >= 0.0))
            return core_fail(mb, "joint coordinate %d: servo gains kp = %.17g, kd = %.17g must be finite and >= 0", c,
                             s->kp_joint[c], s->kd_joint[c]);
    if (act->n_thr < 0 || act->n_thr > TC_MAX_THR || act->n_wheel < 0 || act->n_wheel > TC_MAX_WHEEL)
        return core_fail(mb, "%d thrusters and %d wheels: at most %d and %d", (int)act->n_thr, (int)act->n_wheel,
                         TC_MAX_THR, TC_MAX_WHEEL);
    for (int i = 0; i < act->n_thr; ++i)
        if (!tc_finite(act->thr_r[i], 3) || !tc_finite(act->thr_u[i], 3) || !(sp_dot(act->thr_u[i], act->thr_u[i], 3) > 0.0))
            return core_fail(mb, "thrusters[%d]: position and a non-zero direction must be finite", i);
    for (int k = 0; k < act->n_wheel; ++k)
        if (!tc_finite(act->wheel_axis[k], 3) || !(sp_dot(act->wheel_axis[k], act->wheel_axis[k], 3) > 0.0))
            return core_fail(mb, "wheels[%d]: the axis must be finite and non-zero", k);
    if (tr->kind == TC_QUINTIC) {
        if (!(isfinite(tr->t0) && isfinite(tr->T) && tr->T > 0.0))
            return core_fail(mb, "trajectory: quintic t0 = %.17g, T = %.17g: t0 finite and T > 0", tr->t0, tr->T);
        if (!tc_finite(tr->q0, nq) || !tc_finite(tr->qf, nq))
            return core_fail(mb, "trajectory: quintic q0 / qf must be finite");
        return 0;
    }
    if (tr->kind != TC_TABLE)
        return core_fail(mb, "trajectory kind %d: 0 (table) or 1 (quintic)", (int)tr->kind);
    if (tr->n_knots < 2 || tr->n_knots > TC_MAX_KNOTS)
        return core_fail(mb, "trajectory: %d samples; between 2 and %d", (int)tr->n_knots, TC_MAX_KNOTS);
    for (int k = 0; k < tr->n_knots; ++k) {
        if (!isfinite(tr->t[k]) || !tc_finite(tr->q[k], nq))
            return core_fail(mb, "trajectory.t[%d] = %.17g: the sample and its joint values must be finite", k, tr->t[k]);
        if (k > 0 && !(tr->t[k] > tr->t[k - 1]))
            return core_fail(mb, "trajectory.t[%d] = %.17g: the sample times must increase strictly", k, tr->t[k]);
    }
    return 0;
}

TREECTL_API int tc_init(tc_model *model, const st_params *robot, const tc_actuators *act,
                        const tc_trajectory *traj, const tc_settings *settings, char *msg, size_t msg_len)
{
    core_msgbuf mb = {msg, msg_len};
    if (msg != NULL && msg_len > 0)
        msg[0] = '\0';
    memset(model, 0, sizeof *model);
    if (robot->n_joints < 0 || robot->n_joints > ST_MAX_JOINTS)
        return core_fail(&mb, "robot: %d joints; at most %d", robot->n_joints, ST_MAX_JOINTS);
    st_params all = *robot;   /* the controller's model: every joint follows its command */
    int nq = 0;
    for (int k = 0; k < robot->n_joints; ++k) {
        if (robot->joint[k].mimic_source < 0)
            model->torque[nq++] = robot->joint[k].mode == ST_TORQUE;
        all.joint[k].mode = ST_PRESCRIBED;
    }
    if (st_model_init(&model->tree, &all, msg, msg_len) != 0)
        return 1;
    model->n_q = nq;
    if (tc_check(&mb, act, traj, settings, nq) != 0)
        return 1;
    model->settings = *settings;
    model->act = *act;
    model->traj = *traj;
    for (int i = 0; i < act->n_thr; ++i) {
        const double n = sqrt(sp_dot(act->thr_u[i], act->thr_u[i], 3));
        for (int j = 0; j < 3; ++j)
            model->act.thr_u[i][j] = act->thr_u[i][j] / n;
        sp_cross(act->thr_r[i], model->act.thr_u[i], model->lever[i]);
    }
    for (int k = 0; k < act->n_wheel; ++k) {
        const double n = sqrt(sp_dot(act->wheel_axis[k], act->wheel_axis[k], 3));
        for (int j = 0; j < 3; ++j)
            model->act.wheel_axis[k][j] = act->wheel_axis[k][j] / n;
    }
    if (traj->kind == TC_TABLE)
        for (int c = 0; c < nq; ++c)
            tc_spline_init(model, c);
    /* the paper's gain rule on the locked base (link 0) (docs/reference-model.md §8.2) */
    for (int i = 0; i < 3; ++i) {
        model->gain_e[i][i] = robot->base.mass * settings->kp_bar_p;
        model->gain_de[i][i] = robot->base.mass * settings->kd_bar_p;
        for (int j = 0; j < 3; ++j) {
            model->gain_e[3 + i][3 + j] = settings->kp_bar_o * robot->base.inertia[3 * i + j];
            model->gain_de[3 + i][3 + j] = settings->kd_bar_o * robot->base.inertia[3 * i + j];
        }
        model->ff_limit[i] = settings->ff_limit_F;
        model->ff_limit[3 + i] = settings->ff_limit_T;
        model->pose_des[i] = settings->base_des_r[i];
        model->pose_des[3 + i] = settings->base_des_euler[i];
    }
    return 0;
}

/* ======================================================================
 * feedforward
 * ====================================================================== */

TREECTL_API void tc_feedforward(const tc_model *model, tc_data *data, const st_base *base, const double *q,
                                const double *qd, const double *qdd, double ff[6])
{
    /* the joints' wrench on the base at zero base acceleration, on the robot with every joint prescribed */
    st_reaction_wrench(&model->tree, &data->dyn, base, NULL, q, qd, qdd, ff);
}

/* ======================================================================
 * allocation
 * ====================================================================== */

/* least squares on the passive columns: (B_P^T B_P) z_P = B_P^T b; z zero elsewhere. Returns non-zero if singular. */
static int tc_passive_solve(const double *B, int m, int n, const double *b, const int *passive, double *z)
{
    int idx[TC_MAX_COLS], np = 0;
    for (int j = 0; j < n; ++j) {
        z[j] = 0.0;
        if (passive[j])
            idx[np++] = j;
    }
    double A[TC_MAX_COLS * TC_MAX_COLS], y[TC_MAX_COLS];
    for (int a = 0; a < np; ++a) {
        double s = 0.0;
        for (int r = 0; r < m; ++r)
            s += B[n * r + idx[a]] * b[r];
        y[a] = s;
        for (int c = 0; c < np; ++c) {
            double g = 0.0;
            for (int r = 0; r < m; ++r)
                g += B[n * r + idx[a]] * B[n * r + idx[c]];
            A[np * a + c] = g;
        }
    }
    if (np > 0 && sp_cholesky_solve(A, np, y) != 0)
        return 1;
    for (int a = 0; a < np; ++a)
        z[idx[a]] = y[a];
    return 0;
}

TREECTL_API int tc_nnls(const double *B, int m, int n, const double *b, double *x)
{
    if (m < 1 || m > 6 || n < 0 || n > TC_MAX_COLS)
        return -1;
    int passive[TC_MAX_COLS];
    double z[TC_MAX_COLS], scale = 0.0;
    for (int j = 0; j < n; ++j) {
        x[j] = 0.0;
        passive[j] = 0;
    }
    for (int i = 0; i < m * n; ++i)
        scale = fmax(scale, fabs(B[i]));
    for (int r = 0; r < m; ++r)
        scale = fmax(scale, fabs(b[r]));
    const double tol = 1e-12 * (scale > 0.0 ? scale * scale : 1.0) * (double)(m + n);
    int iter = 0;
    for (; iter < 3 * n + 3; ++iter) {
        double res[6];   /* the residual b - B x, once per iteration */
        for (int r = 0; r < m; ++r) {
            res[r] = b[r];
            for (int k = 0; k < n; ++k)
                res[r] -= B[n * r + k] * x[k];
        }
        int jmax = -1;
        double wmax = tol;
        for (int j = 0; j < n; ++j) {   /* the gradient s = (B^T (b - B x))_j */
            double s = 0.0;
            for (int r = 0; r < m; ++r)
                s += B[n * r + j] * res[r];
            if (!passive[j] && s > wmax) {
                wmax = s;
                jmax = j;
            }
        }
        if (jmax < 0)
            break;   /* Kuhn-Tucker conditions hold */
        passive[jmax] = 1;
        for (int inner = 0; inner <= n; ++inner) {
            if (tc_passive_solve(B, m, n, b, passive, z) != 0) {
                passive[jmax] = 0;   /* a dependent column: leave it out */
                return iter + 1;
            }
            double alpha = 2.0;
            for (int j = 0; j < n; ++j)
                if (passive[j] && z[j] <= 0.0) {
                    const double a = x[j] / (x[j] - z[j]);
                    if (a < alpha)
                        alpha = a;
                }
            if (alpha > 1.0) {   /* z feasible */
                memcpy(x, z, (size_t)n * sizeof(double));
                break;
            }
            for (int j = 0; j < n; ++j) {
                x[j] += alpha * (z[j] - x[j]);
                if (passive[j] && x[j] <= tol) {
                    x[j] = 0.0;
                    passive[j] = 0;
                }
            }
        }
    }
    return iter;
}

/* wheel k works: no flags (NULL) or its flag >= 0.5 (a NaN flag counts as failed, as satctl's) */
static int tc_wheel_works(const double *wheel_ok, int k) { return wheel_ok == NULL || wheel_ok[k] >= 0.5; }

/* the minimum-norm least-squares wheel torques for A tau = rhs over the working wheels (A: their axes as
 * columns; a failed wheel gets 0): tau = A^T (A A^T)^+ rhs, the pseudo-inverse of the 3x3 A A^T by its
 * eigen-decomposition, so a rhs the working axes do not span leaves its least-squares remainder */
static void tc_wheels(const tc_model *m, const double rhs[3], const double *wheel_ok, double *tau)
{
    const int nw = m->act.n_wheel;
    double G[9] = {0};
    for (int k = 0; k < nw; ++k) {
        if (!tc_wheel_works(wheel_ok, k))
            continue;   /* a failed wheel's axis stays out */
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                G[3 * i + j] += m->act.wheel_axis[k][i] * m->act.wheel_axis[k][j];
    }
    double d[3], Q[9], y[3] = {0, 0, 0};
    sp_sym_eigen(G, d, Q);
    const double dmax = fmax(fabs(d[0]), fmax(fabs(d[1]), fabs(d[2])));
    for (int e = 0; e < 3; ++e) {   /* y = Q diag(1/d) Q^T rhs over the non-zero eigenvalues */
        if (!(d[e] > 1e-10 * dmax))
            continue;
        double p = 0.0;
        for (int i = 0; i < 3; ++i)
            p += Q[3 * i + e] * rhs[i];
        for (int i = 0; i < 3; ++i)
            y[i] += Q[3 * i + e] * p / d[e];
    }
    for (int k = 0; k < nw; ++k)
        tau[k] = tc_wheel_works(wheel_ok, k) ? sp_dot(m->act.wheel_axis[k], y, 3) : 0.0;
}

TREECTL_API void tc_allocate(const tc_model *model, const double F0[3], const double T0[3], const double *wheel_ok,
                             double *thrust, double *wheel_tau, double tau_thr[3])
{
    const int nt = model->act.n_thr, nw = model->act.n_wheel;
    double tau[3] = {0, 0, 0};
    if (nt > 0) {
        const int m = nw > 0 ? 3 : 6;   /* with wheels the thrusters take the force; else the whole wrench */
        double B[6 * TC_MAX_COLS], b[6] = {F0[0], F0[1], F0[2], T0[0], T0[1], T0[2]};
        for (int i = 0; i < nt; ++i)
            for (int r = 0; r < 3; ++r) {
                B[nt * r + i] = model->act.thr_u[i][r];
                if (m == 6)
                    B[nt * (3 + r) + i] = model->lever[i][r];
            }
        tc_nnls(B, m, nt, b, thrust);
        for (int i = 0; i < nt; ++i)
            for (int j = 0; j < 3; ++j)
                tau[j] += thrust[i] * model->lever[i][j];   /* Eq. 26 */
    }
    if (nw > 0) {
        double rhs[3];
        for (int j = 0; j < 3; ++j)
            rhs[j] = -(T0[j] - tau[j]);   /* Eq. 27: the base receives -sum tau_k a_k = T0 - tau_thr */
        tc_wheels(model, rhs, wheel_ok, wheel_tau);
    }
    if (tau_thr != NULL)
        memcpy(tau_thr, tau, sizeof tau);
}

/* ======================================================================
 * one step
 * ====================================================================== */

TREECTL_API void tc_step(const tc_model *model, tc_data *data, double t, const double x[12], const double *q_meas,
                         const double *qd_meas, const double *wheel_ok, tc_outputs *out)
{
    const int nq = model->n_q;
    tc_trajectory_at(model, t, out->q, out->qd, out->qdd);
    for (int c = 0; c < nq; ++c)
        out->tau[c] = model->torque[c] ? model->settings.kp_joint[c] * (out->q[c] - q_meas[c]) +
                                             model->settings.kd_joint[c] * (out->qd[c] - qd_meas[c])
                                       : 0.0;
    st_base b;
    memcpy(b.r, x, sizeof b.r);
    sp_euler_xyz(x + 3, b.R);
    memcpy(b.v, x + 6, sizeof b.v);
    memcpy(b.w, x + 9, sizeof b.w);
    if (model->settings.method == TC_FF_PD) {
        double ff[6];
        tc_feedforward(model, data, &b, out->q, out->qd, out->qdd, ff);   /* Eq. 20 */
        ctl_limit(ff, model->ff_limit, out->ff);                           /* Eq. 30 */
    } else {
        memset(out->ff, 0, sizeof out->ff);
    }
    double e[12];
    for (int i = 0; i < 6; ++i)
        e[i] = x[i] - model->pose_des[i];
    memcpy(e + 6, x + 6, 6 * sizeof(double));
    ctl_law(model->gain_e, model->gain_de, e, out->ff, out->cmd);   /* Eq. 21-22 */
    double F0[3], T0[3];
    sp_mattvec(b.R, out->cmd, F0);
    sp_mattvec(b.R, out->cmd + 3, T0);
    tc_allocate(model, F0, T0, wheel_ok, out->thrust, out->wheel_tau, NULL);
}
