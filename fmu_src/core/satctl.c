/*
 * satctl: numerics of the base controller. See satctl.h for what it computes;
 * the Python references are controller/{planning,ik,laws,allocation,
 * internal_model,sensor,base_controller,settings}.py, and every function here
 * follows its reference's order of operations so that both agree to round-off.
 *
 * Pure C11 + libm. No allocation, no global or static mutable state. Uses
 * satdyn only through satdyn.h, and the 3x3 algebra of spatial.h (sp_*). Every
 * private helper is prefixed ctl_, so this file can share a translation unit with
 * satdyn.c and satdyn_model.c (unity build).
 */
#include "satctl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core_msg.h"
#include "ctl_law.h"
#include "spatial.h"

/* inverse kinematics (controller/ik.py): convergence on the task residual (m, rad) and the
 * step (rad), iteration limit, largest joint step of one iteration */
#define CTL_TASK_TOL 1e-12
#define CTL_STEP_TOL 1e-11
#define CTL_MAX_ITERATIONS 100
#define CTL_MAX_STEP 0.2
#define CTL_SNAP 1e-9                     /* planning.py Plan.joints_at: snapping to a sample instant */
#define CTL_PI 3.141592653589793
#define CTL_TWO_PI 6.283185307179586      /* 2.0 * math.pi (exact double doubling) */
#define CTL_RAD_TO_DEG (180.0 / CTL_PI)   /* math.degrees */

/* ======================================================================
 * Messages
 * ====================================================================== */

/* core_msg.h: core_msgbuf and core_fail */

/* A double as Python's repr prints it: the shortest digits that read back to
 * the same double, "1e-05" / "1e+16" outside [1e-4, 1e16), else fixed with
 * at least one decimal ("60.0"). */
typedef struct {
    char s[40];
} ctl_num;

static ctl_num ctl_repr(double x)
{
    ctl_num out;
    if (isnan(x)) {
        strcpy(out.s, "nan");
        return out;
    }
    if (isinf(x)) {
        strcpy(out.s, x < 0 ? "-inf" : "inf");
        return out;
    }
    if (x == 0.0) {
        strcpy(out.s, signbit(x) ? "-0.0" : "0.0");
        return out;
    }
    char e[40];
    for (int p = 1; p <= 17; ++p) {
        snprintf(e, sizeof e, "%.*e", p - 1, x);
        if (strtod(e, NULL) == x)
            break;
    }
    /* e = [-]d[.ddd]e(+|-)XX */
    const char *c = e;
    char digits[24];
    int nd = 0;
    const int neg = *c == '-';
    if (neg)
        ++c;
    for (; *c != '\0' && *c != 'e'; ++c)
        if (*c != '.' && nd < 20)
            digits[nd++] = *c;
    const int exp10 = *c == 'e' ? atoi(c + 1) : 0;
    while (nd > 1 && digits[nd - 1] == '0')
        --nd;
    char *o = out.s;
    if (neg)
        *o++ = '-';
    if (exp10 < -4 || exp10 >= 16) {
        *o++ = digits[0];
        if (nd > 1) {
            *o++ = '.';
            for (int i = 1; i < nd; ++i)
                *o++ = digits[i];
        }
        snprintf(o, sizeof out.s - (size_t)(o - out.s), "e%c%02d", exp10 < 0 ? '-' : '+', abs(exp10));
        return out;
    }
    if (exp10 >= 0) {
        for (int i = 0; i <= exp10; ++i)
            *o++ = i < nd ? digits[i] : '0';
        *o++ = '.';
        if (nd > exp10 + 1)
            for (int i = exp10 + 1; i < nd; ++i)
                *o++ = digits[i];
        else
            *o++ = '0';
    } else {
        *o++ = '0';
        *o++ = '.';
        for (int i = 0; i < -exp10 - 1; ++i)
            *o++ = '0';
        for (int i = 0; i < nd; ++i)
            *o++ = digits[i];
    }
    *o = '\0';
    return out;
}

/* three doubles as Python prints a list of floats: "[0.0, 1.5, nan]" */
typedef struct {
    char s[128];
} ctl_vec;

static ctl_vec ctl_repr3(const double v[3])
{
    ctl_vec out;
    snprintf(out.s, sizeof out.s, "[%s, %s, %s]", ctl_repr(v[0]).s, ctl_repr(v[1]).s, ctl_repr(v[2]).s);
    return out;
}

/* ======================================================================
 * Rotations, in the order of operations of the numpy references (the 3x3
 * algebra is spatial.h's, shared with satdyn)
 * ====================================================================== */

/* R = Rz(psi) Ry(theta) Rx(phi), angles (psi, theta, phi): rotations.py euler_zyx_to_matrix */
static void ctl_euler_zyx(const double e[3], double R[9])
{
    const double cz = cos(e[0]), sz = sin(e[0]), cy = cos(e[1]), sy = sin(e[1]), cx = cos(e[2]), sx = sin(e[2]);
    const double Rz[9] = {cz, -sz, 0.0, sz, cz, 0.0, 0.0, 0.0, 1.0};
    const double Ry[9] = {cy, 0.0, sy, 0.0, 1.0, 0.0, -sy, 0.0, cy};
    const double Rx[9] = {1.0, 0.0, 0.0, 0.0, cx, -sx, 0.0, sx, cx};
    double T[9];
    sp_matmul(Rz, Ry, T);
    sp_matmul(T, Rx, R);
}

/* Rotation vector (axis * angle, angle in [0, pi]) taking R_desired to R_actual: rotations.py
 * rotation_error, through the quaternion of E = Ra Rd^T by Shepperd's method (rotations.py
 * matrix_to_quat, w >= 0): angle = 2 atan2(|q_v|, w), accurate near 0 and near pi. */
static void ctl_rotation_error(const double Ra[9], const double Rd[9], double out[3])
{
    double E[9], q[4];
    sp_matmul_bt(Ra, Rd, E);
    const double tr = E[0] + E[4] + E[8];
    if (tr > 0.0) {
        const double s = 2.0 * sqrt(tr + 1.0);
        q[0] = 0.25 * s;
        q[1] = (E[7] - E[5]) / s;
        q[2] = (E[2] - E[6]) / s;
        q[3] = (E[3] - E[1]) / s;
    } else {
        int i = 0;                               /* the largest diagonal element (first of equals) */
        if (E[4] > E[0]) i = 1;
        if (E[8] > E[4 * i]) i = 2;
        const int j = (i + 1) % 3, k = (i + 2) % 3;
        const double s = 2.0 * sqrt(1.0 + E[4 * i] - E[4 * j] - E[4 * k]);
        q[0] = (E[3 * k + j] - E[3 * j + k]) / s;
        q[1 + i] = 0.25 * s;
        q[1 + j] = (E[3 * j + i] + E[3 * i + j]) / s;
        q[1 + k] = (E[3 * k + i] + E[3 * i + k]) / s;
    }
    if (q[0] < 0.0)
        for (int m = 0; m < 4; ++m)
            q[m] = -q[m];
    const double n = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    const double f = n < 1e-300 ? 2.0 : 2.0 * atan2(n, q[0]) / n;
    for (int m = 0; m < 3; ++m)
        out[m] = q[1 + m] * f;
}

SATCTL_API void satctl_rotation_error(const double R_actual[9], const double R_desired[9], double out[3])
{
    ctl_rotation_error(R_actual, R_desired, out);
}

/* ======================================================================
 * Quintic (Eq. 16-17)
 * ====================================================================== */

SATCTL_API void satctl_quintic(double tau, double s[3]) { ctl_quintic(tau, s); }

/* ======================================================================
 * Settings and model
 * ====================================================================== */

SATCTL_API size_t satctl_model_size(void) { return sizeof(satctl_model); }
SATCTL_API size_t satctl_data_size(void) { return sizeof(satctl_data); }
SATCTL_API size_t satctl_sensor_size(void) { return sizeof(satctl_sensor); }
SATCTL_API size_t satctl_robot_size(void) { return sizeof(satctl_robot); }
SATCTL_API size_t satctl_settings_size(void) { return sizeof(satctl_settings); }

static int ctl_finite3(const double v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

/* controller/settings.py ControllerSettings.validate, message for message (FMU names) */
static int ctl_validate_settings(core_msgbuf *mb, const satctl_settings *s)
{
    if (s->method != SATCTL_FF_PD && s->method != SATCTL_PD && s->method != SATCTL_BACKSTEPPING)
        return core_fail(mb, "method = %d: unknown control law; choose 1 (FF+PD), 2 (PD), 3 (Backstepping)",
                        (int)s->method);
    const struct {
        const char *name;
        double x;
    } positive[] = {
        {"gain.pos.kp_bar", s->kp_bar_p}, {"gain.pos.kd_bar", s->kd_bar_p},
        {"gain.att.kp_bar", s->kp_bar_o}, {"gain.att.kd_bar", s->kd_bar_o},
        {"backstepping.c1_p", s->c1_p}, {"backstepping.c2_p", s->c2_p},
        {"backstepping.c1_o", s->c1_o}, {"backstepping.c2_o", s->c2_o},
        {"ff.limit_F", s->ff_limit_F}, {"ff.limit_T", s->ff_limit_T},
        {"plan.dt", s->plan_dt}, {"mission.tf", s->tf},
    };
    for (size_t i = 0; i < sizeof positive / sizeof positive[0]; ++i)
        if (!(isfinite(positive[i].x) && positive[i].x > 0.0))
            return core_fail(mb, "%s = %s: must be finite and > 0", positive[i].name, ctl_repr(positive[i].x).s);
    /* internal_model.py check_uncertainty */
    const double u = s->uncertainty;
    if (!isfinite(u))
        return core_fail(mb, "model.uncertainty = %s: must be a finite number", ctl_repr(u).s);
    if (!(u > -1.0 && u < 1.0))
        return core_fail(mb, "model.uncertainty = %s: must be in (-1, 1) (the fraction by which the controller "
                            "over- or underestimates every mass and inertia, e.g. 0.05 or -0.05)", ctl_repr(u).s);
    if (s->wheel_failed < 0 || s->wheel_failed > 3)
        return core_fail(mb, "wheel.failed = %d: must be 0 (no failure) or the failed wheel 1, 2 or 3 "
                            "(wheel 4 then takes over its axis)", (int)s->wheel_failed);
    const struct {
        const char *name;
        const double *v;
    } vectors[] = {
        {"mission.target0.r", s->target0_r}, {"mission.target0.euler", s->target0_euler},
        {"mission.targetf.r", s->targetf_r}, {"mission.targetf.euler", s->targetf_euler},
        {"base_des.r", s->base_des_r}, {"base_des.euler", s->base_des_euler},
    };
    for (size_t i = 0; i < sizeof vectors / sizeof vectors[0]; ++i)
        if (!ctl_finite3(vectors[i].v))
            return core_fail(mb, "%s = %s: expected 3 finite numbers", vectors[i].name, ctl_repr3(vectors[i].v).s);
    if (s->plan_dt > s->tf)
        return core_fail(mb, "plan.dt = %s: longer than mission.tf = %s", ctl_repr(s->plan_dt).s, ctl_repr(s->tf).s);
    const struct {
        const char *name;
        const double *e;
        int n;
    } errors[] = {
        {"model.base.mass_error", &s->base_mass_error, 1}, {"model.base.inertia_error", &s->base_inertia_error, 1},
        {"model.armA.mass_error", s->arm_a_mass_error, SAT_NA},
        {"model.armA.inertia_error", s->arm_a_inertia_error, SAT_NA},
        {"model.target.mass_error", &s->target_mass_error, 1},
        {"model.target.inertia_error", &s->target_inertia_error, 1},
        {"model.armB.cross.mass_error", &s->arm_b_cross_mass_error, 1},
        {"model.armB.cross.inertia_error", &s->arm_b_cross_inertia_error, 1},
        {"model.armB.link.mass_error", &s->arm_b_link_mass_error, 1},
        {"model.armB.link.inertia_error", &s->arm_b_link_inertia_error, 1},
        {"model.armB.camera.mass_error", &s->arm_b_camera_mass_error, 1},
        {"model.armB.camera.inertia_error", &s->arm_b_camera_inertia_error, 1},
    };
    for (size_t i = 0; i < sizeof errors / sizeof errors[0]; ++i)
        for (int j = 0; j < errors[i].n; ++j) {
            const double e = errors[i].e[j];
            if (isfinite(e) && e > -1.0)
                continue;
            char where[16] = "";
            if (errors[i].n > 1)
                snprintf(where, sizeof where, "[%d]", j + 1);
            return core_fail(mb, "%s%s = %s: must be a finite relative error > -1 (the internal model's value is "
                                "(1 + model.uncertainty)(1 + error) times the true one)",
                            errors[i].name, where, ctl_repr(e).s);
        }
    static const char quantity[4][6] = {"r", "euler", "v", "w"};
    for (int qi = 0; qi < 4; ++qi) {
        const double *std = s->sensor_std + 3 * qi, *bias = s->sensor_bias + 3 * qi;
        if (!ctl_finite3(std) || std[0] < 0.0 || std[1] < 0.0 || std[2] < 0.0)
            return core_fail(mb, "sensor.%s_std = %s: expected 3 finite numbers >= 0 (standard deviations)",
                            quantity[qi], ctl_repr3(std).s);
        if (!ctl_finite3(bias))
            return core_fail(mb, "sensor.%s_bias = %s: expected 3 finite numbers", quantity[qi], ctl_repr3(bias).s);
    }
    if (s->sensor_delay < 0 || s->sensor_delay > SATCTL_MAX_DELAY)
        return core_fail(mb, "sensor.delay = %d: must be a whole number of control periods in 0..%d",
                        (int)s->sensor_delay, SATCTL_MAX_DELAY);
    if (s->sensor_seed < 0)
        return core_fail(mb, "sensor.seed = %d: must be an integer in 0..2147483647", (int)s->sensor_seed);
    if (s->arm_tracking != SATCTL_TRACK_PLANNED && s->arm_tracking != SATCTL_TRACK_COMPENSATED)
        return core_fail(mb, "arm.tracking = %d: must be 0 (the joints follow the plan) or 1 (solved again for the "
                            "measured base pose every step)", (int)s->arm_tracking);
    if (s->arm_lead < 0 || s->arm_lead > SATCTL_MAX_LEAD)
        return core_fail(mb, "arm.lead = %d: must be a whole number of control periods in 0..%d", (int)s->arm_lead,
                        SATCTL_MAX_LEAD);
    if (s->ff_base_accel != SATCTL_ACCEL_ZERO && s->ff_base_accel != SATCTL_ACCEL_ESTIMATED)
        return core_fail(mb, "ff.base_accel = %d: must be 0 (zero base acceleration) or 1 (estimated from the "
                            "measured velocities)", (int)s->ff_base_accel);
    if (!(isfinite(s->ff_accel_tau) && s->ff_accel_tau >= 0.0))
        return core_fail(mb, "ff.accel_tau = %s: must be finite and >= 0", ctl_repr(s->ff_accel_tau).s);
    /* beyond the reference's checks (after them, so that both name the same first bad variable): */
    /* the plan's size (satctl.h SATCTL_MAX_SAMPLES) */
    const double k_end = ceil(s->tf / s->plan_dt - 1e-9);
    if (!(k_end + 1.0 <= (double)SATCTL_MAX_SAMPLES))
        return core_fail(mb, "plan.dt = %s: mission.tf = %s would need %.17g plan samples, more than %d "
                            "(mission.tf / plan.dt must be <= %d)", ctl_repr(s->plan_dt).s, ctl_repr(s->tf).s,
                        k_end + 1.0, SATCTL_MAX_SAMPLES, SATCTL_MAX_SAMPLES - 1);
    return 0;
}

/* The robot data the controller relies on beyond sat_params (satdyn checks those). */
static int ctl_validate_robot(core_msgbuf *mb, const satctl_robot *r)
{
    for (int i = 0; i < SATCTL_NTHR; ++i)
        if (!ctl_finite3(r->thruster_position[i]) || !ctl_finite3(r->thruster_direction[i]))
            return core_fail(mb, "thrusters[%d]: position and direction must be finite", i);
    for (int i = 0; i < SATCTL_NWHEEL; ++i)
        if (!ctl_finite3(r->wheel_axis[i]))
            return core_fail(mb, "wheels[%d].axis = %s: expected 3 finite numbers", i, ctl_repr3(r->wheel_axis[i]).s);
    for (int j = 0; j < SAT_NQ; ++j) {
        if (!isfinite(r->q_initial[j]))
            return core_fail(mb, "q_initial[%d] = %s: must be finite", j, ctl_repr(r->q_initial[j]).s);
        if (!(isfinite(r->joint_limit[j]) && r->joint_limit[j] > 0.0))
            return core_fail(mb, "joint_limit[%d] = %s: must be finite and > 0", j, ctl_repr(r->joint_limit[j]).s);
    }
    if (!ctl_finite3(r->monitoring_frame_position) || !ctl_finite3(r->monitoring_frame_euler_zyx))
        return core_fail(mb, "target.monitoring_frame: position and euler angles must be finite");
    return 0;
}

/* |a - b| <= atol + rtol |b| per component: numpy.allclose(a, b, atol=1e-12) (rtol 1e-5) */
static int ctl_allclose3(const double a[3], const double b[3])
{
    for (int i = 0; i < 3; ++i)
        if (!(fabs(a[i] - b[i]) <= 1e-12 + 1e-5 * fabs(b[i])))
            return 0;
    return 1;
}

static double ctl_sign(double x)
{
    return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : x);
}

/* controller/allocation.py Allocator.__init__: firing pairs, levers (Eq. 26), wheel map (Eq. 28-29) */
static int ctl_init_allocation(core_msgbuf *mb, satctl_model *m, const satctl_robot *r, int failed)
{
    static const char axis_name[3] = {'x', 'y', 'z'};
    for (int i = 0; i < SATCTL_NTHR; ++i)
        sp_cross(r->thruster_position[i], r->thruster_direction[i], m->lever[i]);
    for (int k = 0; k < 3; ++k) {
        for (int j = 0; j < 2; ++j) {
            const int32_t id = r->thruster_pair[k][j];
            if (id < 1 || id > SATCTL_NTHR)   /* plant/parameters.py _check_cross_references */
                return core_fail(mb, "thruster_pairs.%c: thruster id %d is not in 1..%d", axis_name[k], (int)id,
                                SATCTL_NTHR);
        }
        const int a = r->thruster_pair[k][0] - 1, b = r->thruster_pair[k][1] - 1;
        const double *ua = r->thruster_direction[a], *ub = r->thruster_direction[b];
        const double da = ua[k], db = ub[k];
        double ea[3] = {0.0, 0.0, 0.0}, eb[3] = {0.0, 0.0, 0.0};
        ea[k] = ctl_sign(da);
        eb[k] = ctl_sign(db);
        if (!(ctl_allclose3(ua, ea) && ctl_allclose3(ub, eb) && da * db < 0.0))
            return core_fail(mb, "thruster_pairs.%c = (%d, %d): the pair must push along +%c0 and -%c0, "
                                "got directions %s and %s", axis_name[k], a + 1, b + 1, axis_name[k], axis_name[k],
                            ctl_repr3(ua).s, ctl_repr3(ub).s);
        m->pair_plus[k] = da > 0.0 ? a : b;
        m->pair_minus[k] = da > 0.0 ? b : a;
    }
    if (failed < 0 || failed > 3)
        return core_fail(mb, "wheel.failed = %d: must be 0 (none) or the failed wheel 1, 2 or 3", failed);
    for (int c = 0; c < 4; ++c) {   /* c: the failed wheel, 0 = none */
        int32_t *working = m->working[c];
        if (c == 0) {
            for (int k = 0; k < 3; ++k)
                working[k] = k;
        } else {
            int n = 0;
            for (int k = 0; k < 3; ++k)
                if (k != c - 1)
                    working[n++] = k;
            working[n] = 3;
        }
        double A[9];   /* columns: axes of the working wheels */
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                A[3 * i + j] = r->wheel_axis[working[j]][i];
        const double det = sp_det3(A);
        m->backup_ok[c] = fabs(det) >= 1e-6;
        if (!m->backup_ok[c]) {
            if (c == failed)
                return core_fail(mb, "wheel.failed = %d: the working wheels' axes do not span 3-D", failed);
            continue;
        }
        /* wheel.tau(working) = -A^-1 tau_RW (Eq. 28-29): the adjugate over the determinant */
        double adj[9];
        sp_adjugate3(A, adj);
        for (int i = 0; i < 9; ++i)
            m->wheel_map[c][i] = -(adj[i] / det);
    }
    return 0;
}

/* controller/internal_model.py scaled_parameters: mass x (1+u)(1+e_m), inertia x (1+u)(1+e_J) */
static void ctl_scale_body(sat_body *b, double factor, double e_mass, double e_inertia)
{
    const double fm = factor * (1.0 + e_mass), fj = factor * (1.0 + e_inertia);
    b->mass = b->mass * fm;
    for (int i = 0; i < 9; ++i)
        b->inertia[i] = b->inertia[i] * fj;
}

SATCTL_API int satctl_init(satctl_model *model, const satctl_robot *robot, const satctl_settings *settings,
                           char *msg, size_t msg_len)
{
    core_msgbuf mb = {msg, msg_len};
    if (msg != NULL && msg_len > 0)
        msg[0] = '\0';
    if (model == NULL || robot == NULL || settings == NULL)
        return core_fail(&mb, "satctl_init: model, robot and settings must not be NULL");
    if (ctl_validate_settings(&mb, settings) || ctl_validate_robot(&mb, robot))
        return 1;
    const satctl_settings *s = settings;
    memset(model, 0, sizeof *model);
    model->settings = *s;
    if (ctl_init_allocation(&mb, model, robot, (int)s->wheel_failed))
        return 1;

    /* the internal model: masses and inertias scaled, geometry exact */
    sat_params p = robot->model;
    const double factor = 1.0 + s->uncertainty;
    ctl_scale_body(&p.base, factor, s->base_mass_error, s->base_inertia_error);
    for (int i = 0; i < SAT_NA; ++i)
        ctl_scale_body(&p.arm_a_link[i], factor, s->arm_a_mass_error[i], s->arm_a_inertia_error[i]);
    ctl_scale_body(&p.arm_b_cross, factor, s->arm_b_cross_mass_error, s->arm_b_cross_inertia_error);
    ctl_scale_body(&p.arm_b_link, factor, s->arm_b_link_mass_error, s->arm_b_link_inertia_error);
    ctl_scale_body(&p.arm_b_camera, factor, s->arm_b_camera_mass_error, s->arm_b_camera_inertia_error);
    ctl_scale_body(&p.target, factor, s->target_mass_error, s->target_inertia_error);
    if (sat_model_init(&model->internal, &p, msg, msg_len) != 0)
        return 1;

    /* gains (laws.py pd_gains / backstepping_gains) on the nominal base mass and inertia */
    const double m_b = robot->model.base.mass;
    const double *J_b = robot->model.base.inertia;
    memcpy(model->inertia_b, J_b, sizeof model->inertia_b);
    double kp_p, kd_p, kp_o, kd_o;
    if (s->method == SATCTL_BACKSTEPPING) {
        kp_p = m_b * (1.0 + s->c1_p * s->c2_p);
        kd_p = m_b * (s->c1_p + s->c2_p);
        kp_o = 1.0 + s->c1_o * s->c2_o;
        kd_o = s->c1_o + s->c2_o;
    } else {
        kp_p = m_b * s->kp_bar_p;
        kd_p = m_b * s->kd_bar_p;
        kp_o = s->kp_bar_o;
        kd_o = s->kd_bar_o;
    }
    for (int i = 0; i < 3; ++i) {
        model->gain_e[i][i] = kp_p * 1.0;
        model->gain_de[i][i] = kd_p * 1.0;
        for (int j = 0; j < 3; ++j) {
            model->gain_e[3 + i][3 + j] = kp_o * J_b[3 * i + j];
            model->gain_de[3 + i][3 + j] = kd_o * J_b[3 * i + j];
        }
    }

    /* mission */
    for (int i = 0; i < 3; ++i) {
        model->pose_des[i] = s->base_des_r[i];
        model->pose_des[3 + i] = s->base_des_euler[i];
        model->X0[i] = s->target0_r[i];
        model->X0[3 + i] = s->target0_euler[i];
        model->dX[i] = s->targetf_r[i] - s->target0_r[i];
        model->dX[3 + i] = s->targetf_euler[i] - s->target0_euler[i];
        model->ff_limit[i] = s->ff_limit_F;
        model->ff_limit[3 + i] = s->ff_limit_T;
    }
    sp_euler_xyz(s->base_des_euler, model->base_des_R);
    model->n_samples = (size_t)ceil(s->tf / s->plan_dt - 1e-9) + 1;

    /* planning.py TipOffsets: frame {7} and the monitoring frame in the target frame */
    double R_7t[9];
    sp_euler_xyz(robot->model.target_euler_xyz_in_frame7, R_7t);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            model->R_t7[3 * i + j] = R_7t[3 * j + i];
    for (int i = 0; i < 3; ++i)
        model->p_t7[i] = -model->R_t7[3 * i] * robot->model.target_centroid_in_frame7[0]
                       + -model->R_t7[3 * i + 1] * robot->model.target_centroid_in_frame7[1]
                       + -model->R_t7[3 * i + 2] * robot->model.target_centroid_in_frame7[2];
    ctl_euler_zyx(robot->monitoring_frame_euler_zyx, model->R_tm);
    memcpy(model->p_tm, robot->monitoring_frame_position, sizeof model->p_tm);
    memcpy(model->q_rest, robot->q_initial, sizeof model->q_rest);
    memcpy(model->joint_limit, robot->joint_limit, sizeof model->joint_limit);

    /* sensor.py sensor_for: a sensor only with noise, bias or delay */
    int noisy = 0, biased = 0;
    for (int i = 0; i < SATCTL_NMEAS; ++i) {
        noisy |= s->sensor_std[i] != 0.0;
        biased |= s->sensor_bias[i] != 0.0;
    }
    model->noisy = noisy;
    model->sensor_on = noisy || biased || s->sensor_delay > 0;
    model->stateful = model->sensor_on || s->ff_base_accel == SATCTL_ACCEL_ESTIMATED;
    return 0;
}

SATCTL_API size_t satctl_plan_samples(const satctl_model *model) { return model->n_samples; }

/* ======================================================================
 * Inverse kinematics (controller/ik.py, docs/reference-model.md §6.3)
 * ====================================================================== */

#define CTL_MAXN SAT_NB    /* joints of the larger arm */

/* One arm's IK problem at one pose. */
typedef struct {
    const satctl_model *model;
    satctl_data *data;
    sat_base base;           /* the base at its desired pose */
    int arm;                 /* 0: Arm-a (6-DoF task, 7 joints), 1: Arm-b (5-DoF, 10) */
    int n, m, offset;        /* joints, task rows, first joint in q17 */
    double Rd[9], pd[3];
    double U[6];             /* Arm-b: two unit vectors perpendicular to the desired optical axis */
    double q17[SAT_NQ];
    long sample;             /* sample of the path (for messages), or -1 */
} ctl_ik;

/* "Arm-a" / "Arm-b", with " (sample k of the path)" on a path: the `what` of ik.py's messages */
typedef struct {
    char s[64];
} ctl_what;

static ctl_what ctl_arm_name(const ctl_ik *ik)
{
    ctl_what w;
    if (ik->sample >= 0)
        snprintf(w.s, sizeof w.s, "%s (sample %ld of the path)", ik->arm ? "Arm-b" : "Arm-a", ik->sample);
    else
        snprintf(w.s, sizeof w.s, "%s", ik->arm ? "Arm-b" : "Arm-a");
    return w;
}

/* e = task_d - task(q), J = d task / dq (m x n). Returns non-zero (message written) on a failure. */
static int ctl_residual(ctl_ik *ik, const double *q, double *e, double *J, core_msgbuf *mb)
{
    double R[9], p[3];
    memcpy(ik->q17 + ik->offset, q, (size_t)ik->n * sizeof(double));
    if (ik->arm == 0) {
        sat_arm_a_tip(&ik->model->internal, &ik->data->dyn, &ik->base, ik->q17, p, R, J);
        for (int i = 0; i < 3; ++i)
            e[i] = ik->pd[i] - p[i];
        ctl_rotation_error(ik->Rd, R, e + 3);
        return 0;
    }
    double Jb[6 * SAT_NB];
    sat_arm_b_monitoring(&ik->model->internal, &ik->data->dyn, &ik->base, ik->q17, p, R, Jb);
    const double x[3] = {R[0], R[3], R[6]};
    const double xd[3] = {ik->Rd[0], ik->Rd[3], ik->Rd[6]};
    if (sp_dot(x, xd, 3) <= 0.0)
        return core_fail(mb, "%s: the optical axis turned away from the desired direction", ctl_arm_name(ik).s);
    for (int i = 0; i < 3; ++i)
        e[i] = ik->pd[i] - p[i];
    for (int i = 0; i < 2; ++i)
        e[3 + i] = -sp_dot(ik->U + 3 * i, x, 3);
    memcpy(J, Jb, 3 * SAT_NB * sizeof(double));
    /* d(u . x)/dq = (x cross u) . J_w: rows -(U skew(x)) J_w */
    const double S[9] = {0.0, -x[2], x[1], x[2], 0.0, -x[0], -x[1], x[0], 0.0};
    for (int i = 0; i < 2; ++i) {
        const double *u = ik->U + 3 * i;
        double w[3];
        for (int j = 0; j < 3; ++j)
            w[j] = -(u[0] * S[j] + u[1] * S[3 + j] + u[2] * S[6 + j]);
        for (int c = 0; c < SAT_NB; ++c)
            J[SAT_NB * (3 + i) + c] = w[0] * Jb[SAT_NB * 3 + c] + w[1] * Jb[SAT_NB * 4 + c] + w[2] * Jb[SAT_NB * 5 + c];
    }
    return 0;
}

/* ik.py _iterate with _min_norm_step: q+ = q_rest + J^T (J J^T)^-1 (e + J (q - q_rest)) */
static int ctl_iterate(ctl_ik *ik, double *q, long *iterations, core_msgbuf *mb)
{
    const int n = ik->n, m = ik->m;
    const double *q_rest = ik->model->q_rest + ik->offset;
    double e[6], J[6 * CTL_MAXN], A[36], y[6], d[CTL_MAXN], dq[CTL_MAXN];
    for (int it = 0; it < CTL_MAX_ITERATIONS; ++it) {
        if (ctl_residual(ik, q, e, J, mb))
            return 1;
        for (int k = 0; k < n; ++k)
            d[k] = q[k] - q_rest[k];
        for (int i = 0; i < m; ++i) {
            for (int j = 0; j < m; ++j)
                A[m * i + j] = sp_dot(J + n * i, J + n * j, n);
            y[i] = e[i] + sp_dot(J + n * i, d, n);
        }
        if (sp_cholesky_solve(A, m, y))   /* J J^T is s.p.d. away from singularities */
            return core_fail(mb, "the task Jacobian lost rank: the arm is at a singular configuration");
        double step2 = 0.0;
        for (int k = 0; k < n; ++k) {
            double s = 0.0;
            for (int i = 0; i < m; ++i)
                s += J[n * i + k] * y[i];
            dq[k] = s - d[k];
            step2 += dq[k] * dq[k];
        }
        if (step2 > CTL_MAX_STEP * CTL_MAX_STEP) {
            const double f = CTL_MAX_STEP / sqrt(step2);
            for (int k = 0; k < n; ++k)
                dq[k] *= f;
        }
        for (int k = 0; k < n; ++k)
            q[k] = q[k] + dq[k];
        ++*iterations;
        /* converged: the task was met before this step and the step itself is negligible */
        const double e2 = sp_dot(e, e, m);
        if (step2 < CTL_STEP_TOL * CTL_STEP_TOL && e2 < CTL_TASK_TOL * CTL_TASK_TOL)
            return 0;
        if (it == CTL_MAX_ITERATIONS - 1)
            return core_fail(mb, "%s: the inverse kinematics did not converge in %d iterations (task residual "
                                "%.3g): the desired pose is out of reach", ctl_arm_name(ik).s, CTL_MAX_ITERATIONS,
                            sqrt(e2));
    }
    return 1;
}

/* ik.py _perpendicular_basis: two orthonormal vectors perpendicular to the unit vector x */
static void ctl_perpendicular_basis(const double x[3], double U[6])
{
    const double helper_x[3] = {1.0, 0.0, 0.0}, helper_y[3] = {0.0, 1.0, 0.0};
    double u1[3];
    sp_cross(x, fabs(x[0]) < 0.9 ? helper_x : helper_y, u1);
    const double norm = sqrt(sp_dot(u1, u1, 3));
    for (int i = 0; i < 3; ++i)
        u1[i] = u1[i] / norm;
    memcpy(U, u1, sizeof u1);
    sp_cross(x, u1, U + 3);
}

/* One arm's IK problem for the base pose `base` (NULL: the desired pose the plan is made for). */
static void ctl_ik_setup(ctl_ik *ik, const satctl_model *model, satctl_data *data, int arm, const sat_base *base)
{
    ik->model = model;
    ik->data = data;
    memcpy(ik->base.r, base ? base->r : model->settings.base_des_r, sizeof ik->base.r);
    memcpy(ik->base.R, base ? base->R : model->base_des_R, sizeof ik->base.R);
    memset(ik->base.v, 0, sizeof ik->base.v);
    memset(ik->base.w, 0, sizeof ik->base.w);
    ik->arm = arm;
    ik->n = arm ? SAT_NB : SAT_NA;
    ik->m = arm ? 5 : 6;
    ik->offset = arm ? SAT_NA : 0;
    memcpy(ik->q17, model->q_rest, sizeof ik->q17);
}

/* One arm's desired tip for the target pose X (planning.py desired_tips, docs/reference-model.md §6.1):
 * T_I7,d = T_It T_t7 (Arm-a), T_Im,d = T_It T_tm (Arm-b, with the basis of its axis task) */
static void ctl_ik_target(ctl_ik *ik, const double X[6])
{
    double R_It[9], t[3];
    ctl_euler_zyx(X + 3, R_It);
    sp_matmul(R_It, ik->arm ? ik->model->R_tm : ik->model->R_t7, ik->Rd);
    sp_matvec(R_It, ik->arm ? ik->model->p_tm : ik->model->p_t7, t);
    for (int i = 0; i < 3; ++i)
        ik->pd[i] = X[i] + t[i];
    if (ik->arm) {
        const double xd[3] = {ik->Rd[0], ik->Rd[3], ik->Rd[6]};
        ctl_perpendicular_basis(xd, ik->U);   /* the axis task: u_i . x = 0 with x . x_d > 0 */
    }
}

/* ik.py DualArmIK.solve_arm_a / solve_arm_b: one arm's joints (into q17 at its offset) */
static int ctl_solve_arm(ctl_ik *ik, const double X[6], const double guess[SAT_NQ], double q[SAT_NQ],
                         long *iterations, core_msgbuf *mb)
{
    ctl_ik_target(ik, X);
    double qa[CTL_MAXN];
    memcpy(qa, guess + ik->offset, (size_t)ik->n * sizeof(double));
    if (ctl_iterate(ik, qa, iterations, mb))
        return 1;
    memcpy(q + ik->offset, qa, (size_t)ik->n * sizeof(double));
    return 0;
}

/* ik.py DualArmIK.solve_pose with planning.py desired_tips (docs/reference-model.md §6.1) */
static int ctl_solve_pose(const satctl_model *model, satctl_data *data, const double X[6], const double guess[SAT_NQ],
                          double q[SAT_NQ], long *iterations, long sample, core_msgbuf *mb)
{
    for (int arm = 0; arm < 2; ++arm) {
        ctl_ik ik;
        ctl_ik_setup(&ik, model, data, arm, NULL);
        ik.sample = sample;
        if (ctl_solve_arm(&ik, X, guess, q, iterations, mb))
            return 1;
    }
    return 0;
}

SATCTL_API int satctl_solve_pose(const satctl_model *model, satctl_data *data, const double X[6],
                                 const double guess[SAT_NQ], double q[SAT_NQ], long *iterations,
                                 char *msg, size_t msg_len)
{
    core_msgbuf mb = {msg, msg_len};
    long it = 0;
    if (msg != NULL && msg_len > 0)
        msg[0] = '\0';
    const int rc = ctl_solve_pose(model, data, X, guess, q, &it, -1, &mb);
    if (iterations != NULL)
        *iterations = it;
    return rc;
}

/* planning.py target_trajectory: X(t) = X0 + (Xf - X0) s(t / tf) (Eq. 16) */
static void ctl_target_at(const satctl_model *model, double t, double X[6])
{
    double s[3];
    satctl_quintic(t / model->settings.tf, s);
    for (int i = 0; i < 6; ++i)
        X[i] = model->X0[i] + model->dX[i] * s[0];
}

static void ctl_joint_name(int j, char out[24])
{
    if (j < SAT_NA)
        snprintf(out, 24, "armA.q[%d]", j + 1);
    else
        snprintf(out, 24, "armB.q[%d]", j - SAT_NA + 1);
}

SATCTL_API int satctl_plan(const satctl_model *model, satctl_data *data, double *q_plan, size_t n,
                           long *iterations, char *msg, size_t msg_len)
{
    core_msgbuf mb = {msg, msg_len};
    long it = 0;
    int rc = 0;
    if (msg != NULL && msg_len > 0)
        msg[0] = '\0';
    if (n != model->n_samples) {
        rc = core_fail(&mb, "satctl_plan: the plan has %zu rows, expected satctl_plan_samples() = %zu", n,
                      model->n_samples);
        goto done;
    }
    const double dt = model->settings.plan_dt;
    /* ik.py solve_path: each sample warm-started from the previous solutions */
    for (size_t k = 0; k < n; ++k) {
        double X[6], guess[SAT_NQ];
        ctl_target_at(model, dt * (double)k, X);
        double *qk = q_plan + SAT_NQ * k;
        if (k >= 3) {   /* quadratic extrapolation of the last three solutions */
            for (int j = 0; j < SAT_NQ; ++j)
                guess[j] = 3.0 * (qk[j - SAT_NQ] - qk[j - 2 * SAT_NQ]) + qk[j - 3 * SAT_NQ];
        } else if (k >= 1) {
            memcpy(guess, qk - SAT_NQ, sizeof guess);
        } else {
            memcpy(guess, model->q_rest, sizeof guess);
        }
        if ((rc = ctl_solve_pose(model, data, X, guess, qk, &it, (long)k, &mb)) != 0)
            goto done;
    }
    /* joint limits over the whole path */
    double worst[SAT_NQ], peak[SAT_NQ];
    for (int j = 0; j < SAT_NQ; ++j)
        worst[j] = peak[j] = 0.0;
    for (size_t k = 0; k < n; ++k)
        for (int j = 0; j < SAT_NQ; ++j) {
            const double a = fabs(q_plan[SAT_NQ * k + j]);
            const double r = a / model->joint_limit[j];
            if (r > worst[j])
                worst[j] = r;
            if (a > peak[j])
                peak[j] = a;
        }
    int jw = 0;
    for (int j = 1; j < SAT_NQ; ++j)
        if (worst[j] > worst[jw])
            jw = j;
    if (worst[jw] > 1.0) {
        char name[24];
        ctl_joint_name(jw, name);
        rc = core_fail(&mb, "joint %s reaches %.2f deg, beyond its limit of %.1f deg: the mission is not feasible",
                      name, CTL_RAD_TO_DEG * peak[jw], CTL_RAD_TO_DEG * model->joint_limit[jw]);
    }
done:
    if (iterations != NULL)
        *iterations = it;
    return rc;
}

/* ======================================================================
 * The planned joint motion at t (planning.py Plan.joints_at, central_differences)
 * ====================================================================== */

/* rates and accelerations at sample k by central differences, the arms at rest outside the plan */
static void ctl_sample_rates(const double *q_plan, size_t last, size_t k, double dt, double qd[SAT_NQ],
                             double qdd[SAT_NQ])
{
    const double *qm = q_plan + SAT_NQ * (k > 0 ? k - 1 : 0);
    const double *q0 = q_plan + SAT_NQ * k;
    const double *qp = q_plan + SAT_NQ * (k < last ? k + 1 : last);
    for (int j = 0; j < SAT_NQ; ++j) {
        qd[j] = (qp[j] - qm[j]) / (2.0 * dt);
        qdd[j] = (qp[j] - 2.0 * q0[j] + qm[j]) / (dt * dt);
    }
}

SATCTL_API void satctl_joints_at(const satctl_model *model, const double *q_plan, double t,
                                 double q[SAT_NQ], double qd[SAT_NQ], double qdd[SAT_NQ])
{
    const double dt = model->settings.plan_dt;
    const size_t last = model->n_samples - 1;
    const double x = t / dt;
    if (isnan(x)) {
        for (int j = 0; j < SAT_NQ; ++j)
            q[j] = qd[j] = qdd[j] = x;
        return;
    }
    double k = floor(x);
    double frac = x - k;
    if (frac > 1.0 - CTL_SNAP) {      /* a time a rounding error below a sample instant is that instant */
        k = k + 1.0;
        frac = 0.0;
    } else if (frac < CTL_SNAP) {
        frac = 0.0;
    }
    if (k < 0.0 || k >= (double)last) {
        memcpy(q, q_plan + (k < 0.0 ? 0 : SAT_NQ * last), SAT_NQ * sizeof(double));
        for (int j = 0; j < SAT_NQ; ++j)
            qd[j] = qdd[j] = 0.0;
        return;
    }
    const size_t i = (size_t)k;
    if (frac == 0.0) {
        memcpy(q, q_plan + SAT_NQ * i, SAT_NQ * sizeof(double));
        ctl_sample_rates(q_plan, last, i, dt, qd, qdd);
        return;
    }
    double qd0[SAT_NQ], qdd0[SAT_NQ], qd1[SAT_NQ], qdd1[SAT_NQ];
    ctl_sample_rates(q_plan, last, i, dt, qd0, qdd0);
    ctl_sample_rates(q_plan, last, i + 1, dt, qd1, qdd1);
    const double a = 1.0 - frac;
    const double *q0 = q_plan + SAT_NQ * i, *q1 = q0 + SAT_NQ;
    for (int j = 0; j < SAT_NQ; ++j) {
        q[j] = a * q0[j] + frac * q1[j];
        qd[j] = a * qd0[j] + frac * qd1[j];
        qdd[j] = a * qdd0[j] + frac * qdd1[j];
    }
}

/* ======================================================================
 * Feedforward (Eq. 20), law (Eq. 21-22, docs/reference-model.md §8.5), allocation (Eq. 23-29)
 * ====================================================================== */

SATCTL_API void satctl_feedforward(const satctl_model *model, satctl_data *data, const sat_base *base,
                                   const double accel[6], const double q[SAT_NQ], const double qd[SAT_NQ],
                                   const double qdd[SAT_NQ], double ff[6])
{
    /* the arms' wrench on the base moving with `base` at acceleration accel */
    sat_reaction_wrench(&model->internal, &data->dyn, base, accel, q, qd, qdd, ff);
}

SATCTL_API void satctl_law(const satctl_model *model, const double errors[12], const double ff_limited[6],
                           double u[6])
{
    ctl_law(model->gain_e, model->gain_de, errors, ff_limited, u);   /* laws.py control_wrench */
}

SATCTL_API int satctl_failed_wheel(const satctl_model *model, const double wheel_ok[SATCTL_NWHEEL])
{
    const int set = (int)model->settings.wheel_failed;
    if (set != 0 || wheel_ok == NULL)
        return set;
    for (int k = 0; k < 3; ++k)
        if (!(wheel_ok[k] >= 0.5))   /* a NaN flag counts as failed */
            return model->backup_ok[k + 1] ? k + 1 : 0;
    return 0;
}

SATCTL_API void satctl_allocate(const satctl_model *model, int failed, const double F0[3], const double T0[3],
                                double thrust[SATCTL_NTHR], double wheel_tau[SATCTL_NWHEEL], double tau_thr[3])
{
    if (failed < 0 || failed > 3 || !model->backup_ok[failed])
        failed = (int)model->settings.wheel_failed;
    const int32_t *working = model->working[failed];
    const double *map = model->wheel_map[failed];
    for (int i = 0; i < SATCTL_NTHR; ++i)
        thrust[i] = 0.0;
    for (int k = 0; k < 3; ++k) {   /* Eq. 23-25: F0_k >= 0 fires the +k thruster with F0_k, else the -k one */
        const double f = F0[k], g = -F0[k];
        thrust[model->pair_plus[k]] = f < 0.0 ? 0.0 : f;
        thrust[model->pair_minus[k]] = g < 0.0 ? 0.0 : g;
    }
    double tau[3], rw[3];
    for (int j = 0; j < 3; ++j) {   /* Eq. 26: tau_thr = sum r_i x f_i u_i */
        double s = 0.0;
        for (int i = 0; i < SATCTL_NTHR; ++i)
            s += thrust[i] * model->lever[i][j];
        tau[j] = s;
    }
    for (int j = 0; j < 3; ++j)
        rw[j] = T0[j] - tau[j];      /* Eq. 27: tau_RW */
    for (int k = 0; k < SATCTL_NWHEEL; ++k)
        wheel_tau[k] = 0.0;
    for (int r = 0; r < 3; ++r)      /* Eq. 28-29: wheel.tau(working) = -A^-1 tau_RW */
        wheel_tau[working[r]] = map[3 * r] * rw[0] + map[3 * r + 1] * rw[1] + map[3 * r + 2] * rw[2];
    if (tau_thr != NULL)
        memcpy(tau_thr, tau, sizeof tau);
}

/* ======================================================================
 * Random numbers: xoshiro256++ seeded by splitmix64, normals by Box-Muller
 * ====================================================================== */

static uint64_t ctl_splitmix64(uint64_t *x)
{
    uint64_t z = (*x += UINT64_C(0x9e3779b97f4a7c15));
    z = (z ^ (z >> 30)) * UINT64_C(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94d049bb133111eb);
    return z ^ (z >> 31);
}

static uint64_t ctl_rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

SATCTL_API void satctl_rng_seed(satctl_rng *rng, uint64_t seed)
{
    uint64_t x = seed;
    for (int i = 0; i < 4; ++i)
        rng->s[i] = ctl_splitmix64(&x);
}

SATCTL_API uint64_t satctl_rng_next(satctl_rng *rng)
{
    uint64_t *s = rng->s;
    const uint64_t result = ctl_rotl(s[0] + s[3], 23) + s[0];
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = ctl_rotl(s[3], 45);
    return result;
}

/* n standard normals in pairs; an odd n drops the last pair's second value */
SATCTL_API void satctl_rng_normals(satctl_rng *rng, double *z, size_t n)
{
    const double scale = 1.0 / 9007199254740992.0;   /* 2^-53 */
    for (size_t i = 0; i < n; i += 2) {
        const double u1 = (double)((satctl_rng_next(rng) >> 11) + 1) * scale;   /* (0, 1] */
        const double u2 = (double)(satctl_rng_next(rng) >> 11) * scale;         /* [0, 1) */
        const double r = sqrt(-2.0 * log(u1));
        const double a = CTL_TWO_PI * u2;
        z[i] = r * cos(a);
        if (i + 1 < n)
            z[i + 1] = r * sin(a);
    }
}

/* ======================================================================
 * The sensor (controller/sensor.py): m = x + b + s n, delay line of whole periods
 * ====================================================================== */

static void ctl_draw_noise(const satctl_model *model, satctl_sensor *sensor)
{
    if (model->noisy)
        satctl_rng_normals(&sensor->rng, sensor->noise, SATCTL_NMEAS);
    else
        for (int i = 0; i < SATCTL_NMEAS; ++i)
            sensor->noise[i] = 0.0;
}

SATCTL_API void satctl_sensor_reset(const satctl_model *model, satctl_sensor *sensor)
{
    satctl_rng_seed(&sensor->rng, (uint64_t)model->settings.sensor_seed);
    ctl_draw_noise(model, sensor);
    sensor->head = 0;
    sensor->count = 0;
    sensor->samples = 0;
    for (int i = 0; i < 6; ++i)
        sensor->rate_prev[i] = sensor->accel[i] = 0.0;
    sensor->time_prev = 0.0;
    sensor->rates_held = 0;
}

SATCTL_API void satctl_sensor_measure(const satctl_model *model, satctl_sensor *sensor, const double x[SATCTL_NMEAS],
                                      int commit, double used[SATCTL_NMEAS])
{
    if (!model->sensor_on) {
        if (used != x)
            memcpy(used, x, SATCTL_NMEAS * sizeof(double));
        return;
    }
    const satctl_settings *s = &model->settings;
    double m[SATCTL_NMEAS];
    for (int i = 0; i < SATCTL_NMEAS; ++i)
        m[i] = x[i] + s->sensor_bias[i] + s->sensor_std[i] * sensor->noise[i];
    const int delay = (int)s->sensor_delay;
    const double *src = sensor->count > 0 ? sensor->history[sensor->head] : m;   /* the oldest, else m */
    double out[SATCTL_NMEAS];
    memcpy(out, src, sizeof out);
    if (commit) {
        if (delay > 0) {
            if (sensor->count < delay) {
                memcpy(sensor->history[(sensor->head + sensor->count) % delay], m, sizeof m);
                sensor->count++;
            } else {   /* full: the oldest is dropped */
                memcpy(sensor->history[sensor->head], m, sizeof m);
                sensor->head = (sensor->head + 1) % delay;
            }
        }
        ctl_draw_noise(model, sensor);
        sensor->samples++;
    }
    memcpy(used, out, sizeof out);
}

SATCTL_API int satctl_sensor_active(const satctl_model *model) { return model->stateful; }

SATCTL_API int satctl_sensor_check(const satctl_model *model, const satctl_sensor *sensor, char *msg, size_t msg_len)
{
    core_msgbuf mb = {msg, msg_len};
    if (msg != NULL && msg_len > 0)
        msg[0] = '\0';
    const int delay = (int)model->settings.sensor_delay;
    if (sensor->count < 0 || sensor->count > delay || sensor->head < 0 || (delay > 0 && sensor->head >= delay)
        || (delay == 0 && sensor->head != 0))
        return core_fail(&mb, "sensor state does not fit this sensor (delay %d): %d delayed samples from index %d",
                        delay, (int)sensor->count, (int)sensor->head);
    for (int i = 0; i < SATCTL_NMEAS; ++i)
        if (!isfinite(sensor->noise[i]))
            return core_fail(&mb, "sensor state: noise[%d] = %s is not finite", i, ctl_repr(sensor->noise[i]).s);
    if ((sensor->rng.s[0] | sensor->rng.s[1] | sensor->rng.s[2] | sensor->rng.s[3]) == 0)
        return core_fail(&mb, "sensor state: the random generator's state is all zero");
    if (sensor->samples < 0)
        return core_fail(&mb, "sensor state: %lld samples", (long long)sensor->samples);
    for (int i = 0; i < 6; ++i)
        if (!isfinite(sensor->rate_prev[i]) || !isfinite(sensor->accel[i]))
            return core_fail(&mb, "sensor state: the base acceleration estimate is not finite");
    if (!isfinite(sensor->time_prev) || (sensor->rates_held != 0 && sensor->rates_held != 1))
        return core_fail(&mb, "sensor state: the last measured rates are not valid (time %s, flag %d)",
                        ctl_repr(sensor->time_prev).s, (int)sensor->rates_held);
    return 0;
}

/* ======================================================================
 * Backstepping on the nonlinear attitude kinematics (controller/laws.py backstepping_torque)
 * ====================================================================== */

/* out = M^-1 b for the 3x3 M (adjugate over determinant; here M = E(euler), det = cos(theta)) */
static void ctl_solve3(const double M[9], const double b[3], double out[3])
{
    double adj[9];
    sp_adjugate3(M, adj);
    const double det = sp_det3(M);
    double t[3];
    sp_matvec(adj, b, t);
    for (int i = 0; i < 3; ++i)
        out[i] = t[i] / det;
}

SATCTL_API void satctl_backstepping_torque(const satctl_model *model, const double euler[3], const double w[3],
                                           double T[3])
{
    const satctl_settings *s = &model->settings;
    const double c1 = s->c1_o, c2 = s->c2_o;
    const double ca = cos(euler[0]), sa = sin(euler[0]), cb = cos(euler[1]), sb = sin(euler[1]);
    /* w = E de (inertial angular velocity of R = Rx(a) Ry(b) Rz(c)) */
    const double E[9] = {1.0, 0.0, sb, 0.0, ca, -sa * cb, 0.0, sa, ca * cb};
    double z1[3], de[3], Ez1[3], z2[3];
    for (int i = 0; i < 3; ++i)
        z1[i] = euler[i] - s->base_des_euler[i];
    ctl_solve3(E, w, de);                                   /* de = E^-1 w */
    sp_matvec(E, z1, Ez1);
    for (int i = 0; i < 3; ++i)
        z2[i] = w[i] + c1 * Ez1[i];                         /* z2 = w - alpha, alpha = -c1 E z1 */
    const double da = de[0], db = de[1];
    const double Ed[9] = {0.0, 0.0, cb * db,                /* dE/dt */
                          0.0, -sa * da, -ca * cb * da + sa * sb * db,
                          0.0, ca * da, -sa * cb * da - ca * sb * db};
    double Edz1[3], Ede[3], Et[9], ETz1[3];
    sp_matvec(Ed, z1, Edz1);
    sp_matvec(E, de, Ede);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            Et[3 * i + j] = E[3 * j + i];
    ctl_solve3(Et, z1, ETz1);                               /* E^-T z1 */
    double wd[3];                                           /* dw/dt wanted: dalpha/dt - c2 z2 - E^-T z1 */
    for (int i = 0; i < 3; ++i)
        wd[i] = -c1 * (Edz1[i] + Ede[i]) - c2 * z2[i] - ETz1[i];
    /* T = M wd + w x (M w), M = R J_b R^T: the base alone as a rigid body (its nominal inertia) */
    double R[9], RJ[9], M[9], Mwd[3], Mw[3], g[3];
    sp_euler_xyz(euler, R);
    sp_matmul(R, model->inertia_b, RJ);
    sp_matmul_bt(RJ, R, M);
    sp_matvec(M, wd, Mwd);
    sp_matvec(M, w, Mw);
    sp_cross(w, Mw, g);
    for (int i = 0; i < 3; ++i)
        T[i] = Mwd[i] + g[i];
}

/* ======================================================================
 * Compensated arm tracking (controller/tracking.py)
 * ====================================================================== */

/* R_out = exp(skew(w) dt) R (Rodrigues; the base turning at the inertial rate w for dt, dt of either sign) */
static void ctl_rotate(const double R[9], const double w[3], double dt, double R_out[9])
{
    const double n = sqrt(sp_dot(w, w, 3));
    const double angle = n * dt;
    if (!(n > 0.0) || dt == 0.0) {
        memcpy(R_out, R, 9 * sizeof(double));
        return;
    }
    const double k[3] = {w[0] / n, w[1] / n, w[2] / n};
    double K[9];
    sp_skew(k, K);
    double K2[9], Q[9];
    sp_matmul(K, K, K2);
    const double sn = sin(angle), cs = 1.0 - cos(angle);
    for (int i = 0; i < 9; ++i)
        Q[i] = (i % 4 == 0 ? 1.0 : 0.0) + sn * K[i] + cs * K2[i];
    sp_matmul(Q, R, R_out);
}

/* The base at t + s predicted from its measured state at t: r + v s + a s^2 / 2 and the attitude
 * turned by w s + alpha s^2 / 2 (accel = [a; alpha], NULL: zero). */
static void ctl_predict_base(const sat_base *b, const double accel[6], double s, sat_base *out)
{
    double phi_rate[3];
    for (int i = 0; i < 3; ++i) {
        const double a = accel ? accel[i] : 0.0, al = accel ? accel[3 + i] : 0.0;
        out->r[i] = b->r[i] + s * (b->v[i] + 0.5 * s * a);
        phi_rate[i] = b->w[i] + 0.5 * s * al;
        out->v[i] = b->v[i];
        out->w[i] = b->w[i];
    }
    ctl_rotate(b->R, phi_rate, s, out->R);
}

/* The joint command of compensated tracking (controller/tracking.py): both arms solved for the
 * target's plan X(t_c + k h), k = -1, 0, 1, with the base predicted to each of those instants from
 * its measurement at t (ctl_predict_base, s = t_c - t + k h), warm-started from the plan shifted by
 * the correction at t_c; q at t_c, qd and qdd its central differences, as the plan's. q, qd, qdd: the
 * plan at t_c on entry. An arm whose IK fails at any of the three instants follows the plan.
 * Returns the number of such arms. */
static int ctl_compensate(const satctl_model *model, satctl_data *data, const double *q_plan, double t,
                          double t_c, const sat_base *base, const double accel[6], double q[SAT_NQ],
                          double qd[SAT_NQ], double qdd[SAT_NQ])
{
    const double h = model->settings.plan_dt;
    double qk[3][SAT_NQ], guess[SAT_NQ], q_p[SAT_NQ], qd_p[SAT_NQ], qdd_p[SAT_NQ];
    for (int k = 0; k < 3; ++k)
        memcpy(qk[k], q, sizeof qk[k]);
    int failed = 0;
    for (int arm = 0; arm < 2; ++arm) {
        const int o = arm ? SAT_NA : 0, n = arm ? SAT_NB : SAT_NA;
        int ok = 1;
        for (int k = 0; k < 3 && ok; ++k) {   /* t_c first, then t_c - h and t_c + h */
            const int slot = k == 0 ? 1 : (k == 1 ? 0 : 2);
            const double tk = t_c + (double)(slot - 1) * h;
            double X[6], sv[3];
            satctl_quintic(tk / model->settings.tf, sv);
            for (int i = 0; i < 6; ++i)
                X[i] = model->X0[i] + model->dX[i] * sv[0];
            if (slot == 1) {
                memcpy(guess, q, sizeof guess);
            } else {   /* the plan there plus the correction found at t_c */
                satctl_joints_at(model, q_plan, tk, q_p, qd_p, qdd_p);
                for (int j = 0; j < SAT_NQ; ++j)
                    guess[j] = q_p[j] + (qk[1][j] - q[j]);
            }
            sat_base bk;
            ctl_predict_base(base, accel, tk - t, &bk);
            ctl_ik ik;
            core_msgbuf none = {NULL, 0};
            long it = 0;
            ctl_ik_setup(&ik, model, data, arm, &bk);
            ik.sample = -1;
            ok = ctl_solve_arm(&ik, X, guess, qk[slot], &it, &none) == 0;
        }
        if (!ok) {
            ++failed;
            continue;
        }
        for (int j = o; j < o + n; ++j) {   /* planning.py central_differences */
            qd[j] = (qk[2][j] - qk[0][j]) / (2.0 * h);
            qdd[j] = (qk[2][j] - 2.0 * qk[1][j] + qk[0][j]) / (h * h);
            q[j] = qk[1][j];
        }
    }
    return failed;
}

/* ======================================================================
 * The base acceleration estimate (ff.base_accel = 1; controller/sensor.py AccelerationEstimate)
 * ====================================================================== */

/* [a; alpha] at t from the measured rates [v; w]: the difference with the last committed rates,
 * low-pass filtered (time constant ff.accel_tau); the held estimate when there is no difference
 * to take (the first step, or t not after the last one). commit stores the rates and the estimate. */
static void ctl_estimate_accel(const satctl_model *model, satctl_sensor *sensor, double t, const double rate[6],
                               int commit, double accel[6])
{
    const double dt = t - sensor->time_prev;
    if (sensor->rates_held && dt > 0.0) {
        const double alpha = dt / (model->settings.ff_accel_tau + dt);
        for (int i = 0; i < 6; ++i) {
            const double raw = (rate[i] - sensor->rate_prev[i]) / dt;
            accel[i] = sensor->accel[i] + alpha * (raw - sensor->accel[i]);
        }
    } else {
        memcpy(accel, sensor->accel, 6 * sizeof(double));
    }
    if (commit) {
        memcpy(sensor->accel, accel, 6 * sizeof(double));
        memcpy(sensor->rate_prev, rate, 6 * sizeof(double));
        sensor->time_prev = t;
        sensor->rates_held = 1;
    }
}

/* ======================================================================
 * One control step (controller/base_controller.py BaseController.step)
 * ====================================================================== */

SATCTL_API int satctl_step(const satctl_model *model, satctl_data *data, const double *q_plan,
                           satctl_sensor *sensor, double t, const double x[SATCTL_NMEAS],
                           const double wheel_ok[SATCTL_NWHEEL], int commit, satctl_outputs *out)
{
    const satctl_settings *st = &model->settings;
    double y[SATCTL_NMEAS];
    satctl_sensor_measure(model, sensor, x, commit, y);
    double accel[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};   /* the base acceleration the feedforward uses */
    if (st->ff_base_accel == SATCTL_ACCEL_ESTIMATED)
        ctl_estimate_accel(model, sensor, t, y + 6, commit, accel);
    sat_base b;
    memcpy(b.r, y, sizeof b.r);
    sp_euler_xyz(y + 3, b.R);
    memcpy(b.v, y + 6, sizeof b.v);
    memcpy(b.w, y + 9, sizeof b.w);
    /* the joint command: the plan at t, or, compensated, for the measured base carried to t + lead */
    int failed_arms = 0;
    sat_base bc = b;                /* the base the command is for */
    double tc = t;
    if (st->arm_tracking == SATCTL_TRACK_COMPENSATED) {
        tc = t + (double)st->arm_lead * st->plan_dt;
        ctl_predict_base(&b, st->ff_base_accel == SATCTL_ACCEL_ESTIMATED ? accel : NULL, tc - t, &bc);
    }
    satctl_joints_at(model, q_plan, tc, out->q, out->qd, out->qdd);
    double s[3];                    /* the planned target at tc (Eq. 16-17) */
    satctl_quintic(tc / st->tf, s);
    for (int i = 0; i < 6; ++i)
        out->target[i] = model->X0[i] + model->dX[i] * s[0];
    if (st->arm_tracking == SATCTL_TRACK_COMPENSATED)
        failed_arms = ctl_compensate(model, data, q_plan, t, tc, &b, accel, out->q, out->qd, out->qdd);
    double e[12];                   /* [e_p; e_o; de_p = v; de_o ~ w] */
    for (int i = 0; i < 6; ++i)
        e[i] = y[i] - model->pose_des[i];
    memcpy(e + 6, y + 6, 6 * sizeof(double));
    if (st->method == SATCTL_FF_PD) {
        double ff[6];
        satctl_feedforward(model, data, &bc, accel, out->q, out->qd, out->qdd, ff);   /* Eq. 20 */
        ctl_limit(ff, model->ff_limit, out->ff);   /* Eq. 30: each component clipped (NaN passes, as numpy) */
    } else {
        for (int i = 0; i < 6; ++i)
            out->ff[i] = 0.0;
    }
    satctl_law(model, e, out->ff, out->cmd);                  /* Eq. 21-22 */
    if (st->method == SATCTL_BACKSTEPPING)                    /* attitude on the nonlinear kinematics */
        satctl_backstepping_torque(model, y + 3, y + 9, out->cmd + 3);
    double F0[3], T0[3];            /* base frame {0}: R^T F_c, R^T T_c */
    for (int j = 0; j < 3; ++j) {
        F0[j] = out->cmd[0] * b.R[j] + out->cmd[1] * b.R[3 + j] + out->cmd[2] * b.R[6 + j];
        T0[j] = out->cmd[3] * b.R[j] + out->cmd[4] * b.R[3 + j] + out->cmd[5] * b.R[6 + j];
    }
    satctl_allocate(model, satctl_failed_wheel(model, wheel_ok), F0, T0, out->thrust, out->wheel_tau, NULL);
    return failed_arms;
}
