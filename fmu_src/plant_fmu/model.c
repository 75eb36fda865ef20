/*
 * model.c: the plant FMUs (docs/reference-model.md §7, docs/architecture.md
 * data flow step 3): the CombinedSystem plant and the plant of any tree robot
 * (fmu_src/plant_fmu/tree.py). It implements the model callbacks of
 * fmu_src/fmi/model.h and calls no FMI function; the dynamics are the general tree
 * core's (sattree.h, core_dynamics and core_outputs below), on the robot core_init
 * builds and with the frame outputs of core_reference.h (the reference robot from the
 * parameter values, sattree_reference.h) or core_sattree.h (a robot compiled in), as
 * the generated variables.h chooses.
 *
 * States (inertial frame, at the base frame origin: the reference's base CoM):
 * base.r, base.quat (scalar first, base -> inertial), base.v, base.w, the wheel
 * speeds relative to the base, and the position and rate of every torque joint.
 *
 * Per derivative evaluation at time t:
 *   - joint motion of a prescribed joint by its inputs, extrapolated to second order from
 *     the time they were given: q + qd s + qdd s^2/2, qd + qdd s, qdd (s = t - t_joint);
 *     a torque joint's q, qd are states, its input the generalized force, applied clamped to
 *     +-<joint>.tau_max (the URDF effort) and reported as <joint>.tau_applied;
 *   - thrusters: f_i = clamp(thruster.F[i], 0, Fmax_i) along u_i at r_i (base
 *     frame); force R sum f_i u_i, torque R sum r_i x f_i u_i (Eq. 26);
 *   - wheels: tau_k = clamp(wheel.tau[k], +-tau_max_k), and 0 while
 *     |Omega_k| >= speed_max_k with tau_k speeding the wheel up further (the speed
 *     can pass the limit by at most tau_max h / J in one integration step), and 0 once the
 *     wheel has failed (wheel.ok[k] = 0); J_k dOmega_k/dt = tau_k, the base
 *     receives -R sum tau_k a_k and, through the core, the gyroscopic torque
 *     -w x (R h_w) with h_w = sum J_k Omega_k a_k (a failed wheel's spin included);
 *   - disturbance: dist.F/T plus, if dist.builtin, d0 + d1 sin(2 pi t / period);
 *   - base acceleration from the core: H acc = wrench_ext - bias (composite
 *     inertia of the whole system about the base CoM, Newton-Euler bias).
 *
 * wheel.ok[k] is a discrete variable (MODEL_TIME_EVENTS): 0 from t >= wheel.fail_time[k]
 * on, set at the start, at the end of every accepted Co-Simulation step and in Model Exchange
 * event mode, never inside a step, so that the step ending at the fail time
 * integrates the working wheel and the one starting there the failed one.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "spatial.h"

#define D (&comp->s.data)
#define V(vr) (comp->s.data.real[(vr)])

static const double TWO_PI = 6.28318530717958647692;

/* ------------------------------------------------------------------ */
/* small rotation helpers (quaternions scalar first [w, x, y, z])      */
/* ------------------------------------------------------------------ */

static void quat_multiply(const double a[4], const double b[4], double out[4]) {
    const double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    const double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    const double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    const double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    out[0] = w;
    out[1] = x;
    out[2] = y;
    out[3] = z;
}

/* R = Rx(a) Ry(b) Rz(c) as a quaternion: q = qx(a) qy(b) qz(c). */
static void quat_from_euler_xyz(const double e[3], double q[4]) {
    const double qx[4] = {cos(0.5 * e[0]), sin(0.5 * e[0]), 0.0, 0.0};
    const double qy[4] = {cos(0.5 * e[1]), 0.0, sin(0.5 * e[1]), 0.0};
    const double qz[4] = {cos(0.5 * e[2]), 0.0, 0.0, sin(0.5 * e[2])};
    double t[4];
    quat_multiply(qx, qy, t);
    quat_multiply(t, qz, q);
}

/* Rotation matrix (row-major) of the normalised quaternion. */
static void quat_to_matrix(const double q_in[4], double R[9]) {
    const double n = sqrt(q_in[0] * q_in[0] + q_in[1] * q_in[1] + q_in[2] * q_in[2] + q_in[3] * q_in[3]);
    const double w = q_in[0] / n, x = q_in[1] / n, y = q_in[2] / n, z = q_in[3] / n;
    R[0] = 1 - 2 * (y * y + z * z);
    R[1] = 2 * (x * y - w * z);
    R[2] = 2 * (x * z + w * y);
    R[3] = 2 * (x * y + w * z);
    R[4] = 1 - 2 * (x * x + z * z);
    R[5] = 2 * (y * z - w * x);
    R[6] = 2 * (x * z - w * y);
    R[7] = 2 * (y * z + w * x);
    R[8] = 1 - 2 * (x * x + y * y);
}

/* x limited to [lo, hi] (the actuators' limits, the arguments of asin) */
static double clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

static double clamp_unit(double x) { return clamp(x, -1.0, 1.0); }

/* X-Y-Z Euler angles (a, b, c) of R = Rx(a) Ry(b) Rz(c), b in [-pi/2, pi/2]. */
static void matrix_to_euler_xyz(const double R[9], double e[3]) {
    e[1] = asin(clamp_unit(R[2]));
    e[0] = atan2(-R[5], R[8]);
    e[2] = atan2(-R[1], R[0]);
}

/* ------------------------------------------------------------------ */
/* start values, parameters and initial state                          */
/* ------------------------------------------------------------------ */

void modelSetStartValues(ModelInstance *comp) {
    memcpy(D->real, START_FLOAT64, sizeof(D->real));
    memcpy(D->boolean, START_BOOLEAN, sizeof(D->boolean));
    memcpy(D->int32, START_INT32, sizeof(D->int32));
    D->joint_time = 0.0;
    D->model_ready = false;
    D->eval_valid = false;
}

void modelEnterInitialization(ModelInstance *comp, double startTime) {
    /* joint inputs given before or during initialization hold at the start time */
    D->joint_time = startTime;
    D->model_ready = false;
    D->eval_valid = false;
}

/* the robot: core_init and the pose outputs (after the rotation helpers, which core_pose_output uses) */
#if defined(PLANT_CORE_SATTREE)
#include "core_sattree.h"
#else
#include "core_reference.h"
#endif
#ifndef N_TORQUE_LIMITS /* the core header's torque joints' limits (core_sattree.h); the CombinedSystem has none */
#define N_TORQUE_LIMITS 0
#endif

/* The base acceleration, every coordinate's acceleration and the reaction wrench of one evaluation. */
static void core_dynamics(const CoreModel *model, CoreData *data, Evaluation *e, const double wrench[6]) {
    st_forward_dynamics(model, data, &e->base, e->q, e->qd, e->u, wrench, e->h_wheels, e->acc, e->qdd);
    memcpy(e->reaction, st_data_reaction(data), sizeof(e->reaction));
}

/* The outputs only the core computes: the momentum, the system's centre of mass, the frames' poses (one pass). */
static void core_outputs(const CoreModel *model, CoreData *data, const Evaluation *e, double real[N_VARIABLES]) {
    int frames[AT_LEAST_ONE(N_POSES)] = {0};
    double p[3 * AT_LEAST_ONE(N_POSES)], R[9 * AT_LEAST_ONE(N_POSES)];
#if N_POSES > 0 /* a robot may have no named frame (and no dead loop then for the compiler's bounds checks) */
    for (int f = 0; f < N_POSES; f++) frames[f] = core_pose_frame(f);
#endif
    if (st_outputs(model, data, &e->base, e->q, e->qd, e->h_wheels, &real[VR_MOMENTUM_P], &real[VR_MOMENTUM_L],
                   &real[VR_SYSTEM_COM], N_POSES, frames, p, R) != 0)
        return; /* never: the frames are the robot's */
#if N_POSES > 0
    for (int f = 0; f < N_POSES; f++) core_pose_output(f, &p[3 * f], &R[9 * f], real);
#endif
}

static Status require_positive(ModelInstance *comp, ValueReference vr) {
    if (V(vr) > 0.0) return OK;
    logError(comp, "invalid parameter: %s = %g: must be > 0.", MODEL_VARIABLES[vr].name, V(vr));
    return Error;
}

/* The Co-Simulation integrator's settings (fmu_src/fmi/cosimulation.c). */
static Status check_solver(ModelInstance *comp) {
    const int32_t method = D->int32[VR_SOLVER_METHOD];
    if (method < 0 || method >= N_SOLVER_METHODS) {
        logError(comp, "invalid parameter: solver.method = %d: must be 0 (RK4, fixed substeps of solver.h), "
                 "1 (Bogacki-Shampine 3(2)), 2 (RK4(3)) or 3 (Dormand-Prince 5(4)).", (int)method);
        return Error;
    }
    const double rtol = V(VR_SOLVER_RTOL);
    if (!(rtol >= SOLVER_RTOL_MIN && rtol < 1.0)) {
        logError(comp, "invalid parameter: solver.rtol = %g: must be >= %g (the states' round-off) and < 1.", rtol,
                 SOLVER_RTOL_MIN);
        return Error;
    }
    return require_positive(comp, VR_SOLVER_ATOL);
}

void modelSolverSettings(const ModelInstance *comp, SolverSettings *settings) {
    settings->method = comp->s.data.int32[VR_SOLVER_METHOD];
    settings->h = comp->s.data.real[VR_SOLVER_H];
    settings->rtol = comp->s.data.real[VR_SOLVER_RTOL];
    settings->atol = comp->s.data.real[VR_SOLVER_ATOL];
}

#if N_THRUSTER_F > 0 || N_WHEEL_TAU > 0
/* Copies the unit direction of the 3-vector at vr into out (a direction must not be near zero). */
static Status require_direction(ModelInstance *comp, ValueReference vr, const char *what, double out[3]) {
    const double *v = &V(vr);
    const double norm = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (!(norm >= 0.5)) { /* as plant/parameters.py: a printed unit vector is never this short */
        logError(comp, "invalid parameter: %s = (%g, %g, %g) (norm %g) is not a %s direction.",
                 MODEL_VARIABLES[vr].name, v[0], v[1], v[2], norm, what);
        return Error;
    }
    for (int j = 0; j < 3; j++) out[j] = v[j] / norm;
    return OK;
}
#endif

/* Validates every parameter and builds the core model. */
static Status prepare_model(ModelInstance *comp) {
    if (D->model_ready) return OK;
    if (require_positive(comp, VR_SOLVER_H) > Warning || check_solver(comp) > Warning ||
        require_positive(comp, VR_DIST_PERIOD) > Warning)
        return Error;
#if N_THRUSTER_F > 0 /* a robot may have none (and no dead loop then for the compiler's bounds checks) */
    for (int i = 0; i < N_THRUSTER_FMAX; i++) {
        if (require_positive(comp, VR_THRUSTER_FMAX + i) > Warning) return Error;
        if (require_direction(comp, VR_THRUSTER_U + 3 * i, "thrust", D->thruster_u[i]) > Warning) return Error;
    }
#endif
#if N_WHEEL_TAU > 0 /* a robot may have none */
    for (int k = 0; k < N_WHEEL_J; k++) {
        if (require_positive(comp, VR_WHEEL_J + k) > Warning || require_positive(comp, VR_WHEEL_TAU_MAX + k) > Warning ||
            require_positive(comp, VR_WHEEL_SPEED_MAX + k) > Warning)
            return Error;
        if (require_direction(comp, VR_WHEEL_AXIS + 3 * k, "spin-axis", D->wheel_axis[k]) > Warning) return Error;
    }
#endif
#if N_TORQUE_LIMITS > 0 /* a robot may have no torque joint */
    for (int i = 0; i < N_TORQUE_LIMITS; i++)
        if (require_positive(comp, TORQUE_LIMITS[i][1]) > Warning) return Error;
#endif
    char named[640];
    if (core_init(&D->model, D->real, named, sizeof(named)) != 0) {
        logError(comp, "invalid parameter: %s.", named);
        return Error;
    }
    D->model_ready = true;
    return OK;
}

/* The state vector the parameters prescribe at the start. */
static void initial_state_vector(const ModelInstance *comp, double x[NX]) {
    double real[N_VARIABLES];
    memcpy(real, comp->s.data.real, sizeof(real));
    double q[4];
    quat_from_euler_xyz(&real[VR_BASE_EULER0], q);
    for (int j = 0; j < 3; j++) {
        real[VR_BASE_R + j] = real[VR_BASE_R0 + j];
        real[VR_BASE_V + j] = real[VR_BASE_V0 + j];
        real[VR_BASE_W + j] = real[VR_BASE_W0 + j];
    }
    for (int j = 0; j < 4; j++) real[VR_BASE_QUAT + j] = q[j];
    for (int k = 0; k < N_WHEEL_SPEED; k++) real[VR_WHEEL_SPEED + k] = real[VR_WHEEL_SPEED0 + k];
    for (int c = 0; c < N_COORDS; c++) {
        if (!COORD_TORQUE[c]) continue;
        real[COORD_Q[c]] = real[COORD_Q0[c]];
        real[COORD_QD[c]] = real[COORD_QD0[c]];
    }
    for (int i = 0; i < NX; i++) x[i] = real[STATE_VRS[i]];
}

static bool initializing(const ModelInstance *comp) {
    return comp->s.state == Instantiated || comp->s.state == InitializationMode;
}

/* wheel.ok: a wheel has failed from its fail time on */
void modelUpdateDiscreteStates(ModelInstance *comp) {
    for (int k = 0; k < N_WHEEL_OK; k++) {
        const double ok = comp->s.time >= V(VR_WHEEL_FAIL_TIME + k) ? 0.0 : 1.0;
        if (V(VR_WHEEL_OK + k) != ok) D->eval_valid = false; /* the derivatives change with it */
        V(VR_WHEEL_OK + k) = ok;
    }
}

/* the next fail time after t */
double modelNextEventTime(const ModelInstance *comp, double t) {
    double next = INFINITY;
    for (int k = 0; k < N_WHEEL_FAIL_TIME; k++) {
        const double fail = comp->s.data.real[VR_WHEEL_FAIL_TIME + k];
        if (fail > t && fail < next) next = fail;
    }
    return next;
}

/* Before the end of initialization the states follow the parameters (and wheel.ok the start time). */
static Status sync_initial(ModelInstance *comp) {
    if (!initializing(comp)) return OK;
    if (prepare_model(comp) > Warning) return Error;
    double x[NX];
    initial_state_vector(comp, x);
    modelSetContinuousStates(comp, x);
    modelUpdateDiscreteStates(comp);
    return OK;
}

Status modelExitInitialization(ModelInstance *comp) {
    return sync_initial(comp);
}

/* ------------------------------------------------------------------ */
/* variables                                                           */
/* ------------------------------------------------------------------ */

double modelGetFloat64(const ModelInstance *comp, ValueReference vr) {
    switch (vr) { /* the integrator's counters live in the generic part of the FMU state */
        case VR_SOLVER_STEPS: return comp->s.solver.steps;
        case VR_SOLVER_REJECTED: return comp->s.solver.rejected;
        case VR_SOLVER_EVALUATIONS: return comp->s.solver.evaluations;
        default: return comp->s.data.real[vr];
    }
}

bool modelGetBoolean(const ModelInstance *comp, ValueReference vr) { return comp->s.data.boolean[vr]; }

int32_t modelGetInt32(const ModelInstance *comp, ValueReference vr) { return comp->s.data.int32[vr]; }

Status modelSetInt32(ModelInstance *comp, ValueReference vr, int32_t value) {
    D->eval_valid = false;
    if (MODEL_VARIABLES[vr].causality == CausalityParameter) D->model_ready = false;
    D->int32[vr] = value;
    return OK;
}

/* The joint coordinates and their inputs at the current time: a prescribed joint's position and rate
 * extrapolated from its inputs (u its acceleration), a torque joint's from its states (u its force). */
static void joint_motion(const ModelInstance *comp, double q[N_COORDS_ALLOC], double qd[N_COORDS_ALLOC],
                         double u[N_COORDS_ALLOC]) {
    const double *v = comp->s.data.real;
    const double s = comp->s.time - comp->s.data.joint_time;
    for (int i = 0; i < N_COORDS; i++) {
        const double q0 = v[COORD_Q[i]], qd0 = v[COORD_QD[i]], input = v[COORD_U[i]];
        u[i] = input;
        if (COORD_TORQUE[i]) {
            q[i] = q0;
            qd[i] = qd0;
            continue;
        }
        q[i] = q0 + s * (qd0 + 0.5 * s * input);
        qd[i] = qd0 + s * input;
    }
}

/* vr is an input of a prescribed joint (q, qd or qdd; their value references are consecutive) */
static bool is_joint_input(ValueReference vr) {
    const long v = (long)vr;
    return v >= JOINT_INPUT_FIRST && v < JOINT_INPUT_END;
}

Status modelSetFloat64(ModelInstance *comp, ValueReference vr, double value) {
    D->eval_valid = false;
    if (is_joint_input(vr) && !initializing(comp) && comp->s.time != D->joint_time) {
        /* a new joint input at a later time: continue every prescribed joint's extrapolation up to now first */
        double q[N_COORDS_ALLOC], qd[N_COORDS_ALLOC], u[N_COORDS_ALLOC];
        joint_motion(comp, q, qd, u);
        for (int i = 0; i < N_COORDS; i++) {
            if (COORD_TORQUE[i]) continue;
            V(COORD_Q[i]) = q[i];
            V(COORD_QD[i]) = qd[i];
        }
        D->joint_time = comp->s.time;
    }
    if (MODEL_VARIABLES[vr].causality == CausalityParameter) D->model_ready = false;
    V(vr) = value;
    return OK;
}

Status modelSetBoolean(ModelInstance *comp, ValueReference vr, bool value) {
    D->eval_valid = false;
    if (MODEL_VARIABLES[vr].causality == CausalityParameter) D->model_ready = false;
    D->boolean[vr] = value;
    return OK;
}

/* ------------------------------------------------------------------ */
/* dynamics                                                            */
/* ------------------------------------------------------------------ */

void modelGetContinuousStates(const ModelInstance *comp, double x[]) {
    if (initializing(comp)) {
        initial_state_vector(comp, x);
        return;
    }
    for (int i = 0; i < NX; i++) x[i] = comp->s.data.real[STATE_VRS[i]];
}

void modelSetContinuousStates(ModelInstance *comp, const double x[]) {
    for (int i = 0; i < NX; i++) V(STATE_VRS[i]) = x[i];
}

ValueReference modelStateValueReference(size_t i) { return STATE_VRS[i]; }

double modelStateNominal(size_t i) { return STATE_NOMINALS[i]; }

void modelAfterSubstep(ModelInstance *comp) {
    double *q = &V(VR_BASE_QUAT);
    const double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int j = 0; j < 4; j++) q[j] /= n;
}

/* Everything at the current time and state; writes the derivatives and the applied actuator values. */
static Status evaluate_plant(ModelInstance *comp, Evaluation *e) {
    D->eval_valid = false;
    if (prepare_model(comp) > Warning) return Error;
    const double *quat = &V(VR_BASE_QUAT);
    const double qn = sqrt(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3]);
    if (!(qn > 1e-6)) {
        logError(comp, "base.quat = (%g, %g, %g, %g) is not an attitude (norm %g).", quat[0], quat[1], quat[2],
                 quat[3], qn);
        return Error;
    }
    for (int j = 0; j < 3; j++) {
        e->base.r[j] = V(VR_BASE_R + j);
        e->base.v[j] = V(VR_BASE_V + j);
        e->base.w[j] = V(VR_BASE_W + j);
    }
    quat_to_matrix(quat, e->base.R);
    joint_motion(comp, e->q, e->qd, e->u);
#if N_TORQUE_LIMITS > 0 /* a torque joint's generalized force, clamped to its limit */
    for (int i = 0; i < N_TORQUE_LIMITS; i++) {
        const int c = TORQUE_LIMITS[i][0];
        const double tmax = V(TORQUE_LIMITS[i][1]);
        e->u[c] = clamp(e->u[c], -tmax, tmax);
        V(TORQUE_LIMITS[i][2]) = e->u[c];
    }
#endif

    /* thrusters (Eq. 26): force and torque in the base frame */
    double F0[3] = {0, 0, 0}, T0[3] = {0, 0, 0};
#if N_THRUSTER_F > 0 /* a robot may have none (and no dead loop then for the compiler's bounds checks) */
    for (int i = 0; i < N_THRUSTER_F; i++) {
        const double fmax = V(VR_THRUSTER_FMAX + i);
        const double f = clamp(V(VR_THRUSTER_F + i), 0.0, fmax);
        V(VR_THRUSTER_F_APPLIED + i) = f;
        const double *u = D->thruster_u[i];
        const double *r = &V(VR_THRUSTER_R + 3 * i);
        double lever[3];
        sp_cross(r, u, lever);
        for (int j = 0; j < 3; j++) {
            F0[j] += f * u[j];
            T0[j] += f * lever[j];
        }
    }
#endif
    /* reaction wheels: motor torque on the wheel, its reaction on the base, spin momentum */
    for (int j = 0; j < 3; j++) e->h_wheels[j] = 0.0;
#if N_WHEEL_TAU > 0 /* a robot may have none */
    for (int k = 0; k < N_WHEEL_TAU; k++) {
        const double tmax = V(VR_WHEEL_TAU_MAX + k), smax = V(VR_WHEEL_SPEED_MAX + k);
        const double speed = V(VR_WHEEL_SPEED + k), J = V(VR_WHEEL_J + k);
        double tau = clamp(V(VR_WHEEL_TAU + k), -tmax, tmax);
        if ((speed >= smax && tau > 0.0) || (speed <= -smax && tau < 0.0)) tau = 0.0;
        if (V(VR_WHEEL_OK + k) == 0.0) tau = 0.0; /* failed: no motor torque */
        V(VR_WHEEL_TAU_APPLIED + k) = tau;
        V(VR_DER_WHEEL_SPEED + k) = tau / J;
        const double *a = D->wheel_axis[k];
        for (int j = 0; j < 3; j++) {
            T0[j] -= tau * a[j];
            e->h_wheels[j] += J * speed * a[j];
        }
    }
#endif
    sp_matvec(e->base.R, F0, &e->control[0]);   /* to inertial axes */
    sp_matvec(e->base.R, T0, &e->control[3]);

    /* disturbance (docs/reference-model.md §8.4) */
    const double s = D->boolean[VR_DIST_BUILTIN] ? sin(TWO_PI * comp->s.time / V(VR_DIST_PERIOD)) : 0.0;
    const double on = D->boolean[VR_DIST_BUILTIN] ? 1.0 : 0.0;
    for (int j = 0; j < 3; j++) {
        e->disturbance[j] = V(VR_DIST_F + j) + on * (V(VR_DIST_F0 + j) + V(VR_DIST_F1 + j) * s);
        e->disturbance[3 + j] = V(VR_DIST_T + j) + on * (V(VR_DIST_T0 + j) + V(VR_DIST_T1 + j) * s);
    }
    double wrench[6];
    for (int j = 0; j < 6; j++) wrench[j] = e->control[j] + e->disturbance[j];

    core_dynamics(&D->model, &comp->work.data, e, wrench);

    /* state derivatives: dq/dt = 0.5 [0, w] (x) q with w inertial */
    const double wq[4] = {0.0, e->base.w[0], e->base.w[1], e->base.w[2]};
    double dq[4];
    quat_multiply(wq, quat, dq);
    for (int j = 0; j < 4; j++) V(VR_DER_BASE_QUAT + j) = 0.5 * dq[j];
    for (int j = 0; j < 3; j++) {
        V(VR_DER_BASE_R + j) = e->base.v[j];
        V(VR_DER_BASE_V + j) = e->acc[j];
        V(VR_DER_BASE_W + j) = e->acc[3 + j];
    }
    for (int c = 0; c < N_COORDS; c++) {
        if (!COORD_TORQUE[c]) continue;
        V(COORD_DER_Q[c]) = e->qd[c];
        V(COORD_DER_QD[c]) = e->qdd[c];
        if (!isfinite(e->qdd[c])) {
            logError(comp, "the acceleration of %s is not finite at t = %.9g s (%g).", MODEL_VARIABLES[COORD_QD[c]].name,
                     comp->s.time, e->qdd[c]);
            return Error;
        }
    }
    for (int j = 0; j < 6; j++) {
        if (!isfinite(e->acc[j])) {
            logError(comp, "the base acceleration is not finite at t = %.9g s (component %d = %g).", comp->s.time,
                     j + 1, e->acc[j]);
            return Error;
        }
    }
    return OK;
}

/* The continuous states as evaluate_plant reads them. */
static void state_values(const ModelInstance *comp, double x[NX]) {
    for (int i = 0; i < NX; i++) x[i] = comp->s.data.real[STATE_VRS[i]];
}

/* The evaluation at the current time, states, inputs and parameters (NULL: it failed, logged). The last one
 * is reused when it was made at exactly this time and these states (bit for bit) and nothing else it reads
 * has changed since (eval_valid, cleared by every set and every change of wheel.ok); its derivatives and
 * applied values are still in the variables. The FSAL stage of the Co-Simulation methods evaluates the
 * end of a step with the inputs of the step, so the outputs read after a doStep need no new evaluation
 * (unless the quaternion projection or an event changed something there). PLANT_NO_EVAL_REUSE: always a
 * new evaluation (the tests' reference build). */
static const Evaluation *evaluation(ModelInstance *comp) {
    double x[NX];
    state_values(comp, x);
#ifndef PLANT_NO_EVAL_REUSE
    if (D->eval_valid && memcmp(&D->eval_time, &comp->s.time, sizeof(double)) == 0 &&
        memcmp(D->eval_x, x, sizeof(x)) == 0)
        return &D->eval;
#endif
    if (evaluate_plant(comp, &D->eval) > Warning) return NULL;
    D->eval_time = comp->s.time;
    memcpy(D->eval_x, x, sizeof(x));
    D->eval_valid = true;
    return &D->eval;
}

Status modelGetDerivatives(ModelInstance *comp, double dx[]) {
    if (sync_initial(comp) > Warning) return Error;
    if (!evaluation(comp)) return Error;
    for (int i = 0; i < NX; i++) dx[i] = V(DERIVATIVE_VRS[i]);
    return OK;
}

Status modelCalculateValues(ModelInstance *comp) {
    if (sync_initial(comp) > Warning) return Error;
    const Evaluation *e = evaluation(comp);
    if (!e) return Error;
    for (int j = 0; j < 3; j++) {
        V(VR_REACTION_F + j) = e->reaction[j];
        V(VR_REACTION_T + j) = e->reaction[3 + j];
        V(VR_CONTROL_F + j) = e->control[j];
        V(VR_CONTROL_T + j) = e->control[3 + j];
        V(VR_DIST_F_APPLIED + j) = e->disturbance[j];
        V(VR_DIST_T_APPLIED + j) = e->disturbance[3 + j];
    }
    matrix_to_euler_xyz(e->base.R, &V(VR_BASE_EULER));
    core_outputs(&D->model, &comp->work.data, e, D->real);
    return OK;
}
