/*
 * treectl: numerics of the FF+PD base-stabilisation controller for any free-floating tree robot
 * (issue 16), on the general tree core sattree (sattree.h). The law is the reference controller's
 * (docs/reference-model.md §8, satctl.h) with the robot's own model in the feedforward:
 *
 *   - trajectory (the joint command, one row per independent joint): a sampled table t_k, q_k
 *     evaluated by a clamped C2 cubic spline per coordinate (end rates zero: the table is a
 *     rest-to-rest motion, and outside it the command holds the end sample at zero rate), or a
 *     joint-space quintic q0 -> qf over [t0, t0 + T], q = q0 + (qf - q0) s((t - t0) / T) with
 *     s = 10 tau^3 - 15 tau^4 + 6 tau^5 (ctl_law.h), held outside;
 *   - feedforward (Eq. 20): the joints' wrench on the base, [F; T] about the base frame origin
 *     (inertial axes), for the commanded joint motion at the measured base pose and twist with
 *     the base acceleration zero, from the tree core run with every joint prescribed; the limiter
 *     (Eq. 30) clips each component;
 *   - law (Eq. 21-22): F_c = -sat(F_ff) - Kp_p e_p - Kd_p v, T_c = -sat(T_ff) - Kp_o e_o - Kd_o w,
 *     e_p = r - r_des, e_o = euler - euler_des (X-Y-Z), with the paper's gain rule on the locked
 *     base (link 0): Kp_p = m_b kp_bar_p I3, Kd_p = m_b kd_bar_p I3, Kp_o = kp_bar_o J_b,
 *     Kd_o = kd_bar_o J_b, J_b the base's inertia about its CoM in the base frame (§8.2);
 *     method PD is the same law without feedforward (ids of controller/laws.py);
 *   - torque-driven joints: tau = kp_j (q_cmd - q) + kd_j (qd_cmd - qd); prescribed joints
 *     output the command q, qd, qdd;
 *   - allocation (base frame, F0 = R^T F_c, T0 = R^T T_c): with wheels, the thrusters take the
 *     force by non-negative least squares on their directions, min |U f - F0| with f >= 0
 *     (Lawson-Hanson; exact when F0 lies in the cone of the directions), their torque
 *     tau_thr = sum f_i r_i x u_i (about the base frame origin) goes to the wheels, which
 *     solve A tau_w = -(T0 - tau_thr) in the minimum-norm least-squares sense (A their axes;
 *     the base receives -tau_w,k a_k; Eq. 26-27 generalised) over the working wheels only (the plant's
 *     wheel.ok[k] flags: a failed wheel gets 0, the thrusters keep the force; if the working axes do not
 *     span the torque demand, its least-squares remainder is left unrealised). Without wheels the thrusters take
 *     the whole wrench, min |[U; r x U] f - [F0; T0]|, f >= 0; without thrusters the wheels take
 *     the torque alone. Thrust limits are the plant's (it clips).
 *
 * Pure C11 + libm; no allocation, no global or static mutable state. As satctl, the constant
 * model (tc_model, built by tc_init from the robot, its actuators, the trajectory and the
 * settings) and the workspace (tc_data) are plain, fixed-size, pointer-free structs.
 * Capacity: TC_MAX_KNOTS table samples, TC_MAX_THR thrusters, TC_MAX_WHEEL wheels (each
 * overridable with -D; a generated FMU sizes them exactly); joint coordinates: sattree's
 * ST_MAX_JOINTS. The Python binding is controller/tree_controller.py.
 */
#ifndef TREECTL_H
#define TREECTL_H

#include <stddef.h>
#include <stdint.h>

#include "sattree.h"

#include "core_api.h"

/* TREECTL_API: the linkage of the public functions (core_api.h; controller/tree_controller.py's library:
 * TREECTL_BUILD_SHARED, an FMU's unity build: TREECTL_STATIC). */
#ifndef TREECTL_API
#  if defined(TREECTL_BUILD_SHARED)
#    define TREECTL_API CORE_API_EXPORT
#  elif defined(TREECTL_STATIC)
#    define TREECTL_API CORE_API_STATIC
#  else
#    define TREECTL_API
#  endif
#endif

#ifndef TC_MAX_KNOTS
#  define TC_MAX_KNOTS 512
#endif
#ifndef TC_MAX_THR
#  define TC_MAX_THR 24
#endif
#ifndef TC_MAX_WHEEL
#  define TC_MAX_WHEEL 8
#endif
#define TC_MAX_Q ST_MAX_JOINTS
#define TC_MAX_COLS (TC_MAX_THR > 6 ? TC_MAX_THR : 6)

/* control laws (FMU parameter `method`; controller/laws.py's ids) */
enum { TC_FF_PD = 1, TC_PD = 2 };
/* trajectory kinds */
enum { TC_TABLE = 0, TC_QUINTIC = 1 };

/* The joint command: a table (t[n_knots] strictly increasing, q[k][c]) or a quintic (t0, T, q0, qf). */
typedef struct {
    int32_t kind;
    int32_t n_knots;
    double t[TC_MAX_KNOTS];
    double q[TC_MAX_KNOTS][TC_MAX_Q];
    double t0, T;
    double q0[TC_MAX_Q], qf[TC_MAX_Q];
} tc_trajectory;

/* The actuators, base frame (plant/actuators.py): thruster positions from the base frame origin,
 * unit force directions; unit wheel axes. */
typedef struct {
    int32_t n_thr, n_wheel;
    double thr_r[TC_MAX_THR][3];
    double thr_u[TC_MAX_THR][3];
    double wheel_axis[TC_MAX_WHEEL][3];
} tc_actuators;

/* The parameters (the FMU's; names in comments). */
typedef struct {
    int32_t method;                        /* method: 1 FF+PD, 2 PD */
    double kp_bar_p, kd_bar_p;             /* gain.pos.kp_bar, gain.pos.kd_bar */
    double kp_bar_o, kd_bar_o;             /* gain.att.kp_bar, gain.att.kd_bar */
    double ff_limit_F, ff_limit_T;         /* ff.limit_F, ff.limit_T */
    double base_des_r[3], base_des_euler[3];   /* base_des.r, base_des.euler (X-Y-Z) */
    double kp_joint[TC_MAX_Q], kd_joint[TC_MAX_Q];   /* <joint>.kp, <joint>.kd (torque joints) */
} tc_settings;

/* What one step computes. */
typedef struct {
    double q[TC_MAX_Q], qd[TC_MAX_Q], qdd[TC_MAX_Q];   /* the joint command */
    double tau[TC_MAX_Q];                  /* torque joints' servo torque (0 for prescribed ones) */
    double thrust[TC_MAX_THR];             /* thruster.F */
    double wheel_tau[TC_MAX_WHEEL];        /* wheel.tau */
    double cmd[6];                         /* [F_c; T_c], inertial, T about the base frame origin */
    double ff[6];                          /* the limited feedforward */
} tc_outputs;

/* The constant model (fields private to treectl.c). */
typedef struct {
    tc_settings settings;
    tc_actuators act;
    tc_trajectory traj;
    double m2[TC_MAX_KNOTS][TC_MAX_Q];     /* the table's spline: second derivatives at the samples */
    st_model tree;                         /* the robot with every joint prescribed */
    int32_t n_q;
    int32_t torque[TC_MAX_Q];              /* coordinate is torque-driven (in the robot as given) */
    double gain_e[6][6], gain_de[6][6];
    double ff_limit[6];
    double pose_des[6];
    double lever[TC_MAX_THR][3];           /* r_i x u_i */
} tc_model;

/* Workspace. */
typedef struct {
    st_data dyn;
} tc_data;

TREECTL_API size_t tc_model_size(void);
TREECTL_API size_t tc_data_size(void);
TREECTL_API size_t tc_trajectory_size(void);
TREECTL_API size_t tc_actuators_size(void);
TREECTL_API size_t tc_settings_size(void);
TREECTL_API size_t tc_outputs_size(void);

/* Builds the model. Returns 0, else non-zero with a message naming the element or parameter
 * (e.g. "trajectory.t[3] = 0.5: the sample times must increase strictly"). */
TREECTL_API int tc_init(tc_model *model, const st_params *robot, const tc_actuators *act,
                        const tc_trajectory *traj, const tc_settings *settings, char *msg, size_t msg_len);

TREECTL_API int tc_n_q(const tc_model *model);

/* The joint command at t: q, qd, qdd of every coordinate. */
TREECTL_API void tc_trajectory_at(const tc_model *model, double t, double *q, double *qd, double *qdd);

/* The feedforward before the limiter: the joints' wrench on the base (about its frame origin) for the
 * joint motion q, qd, qdd with the base at `base` and zero base acceleration. */
TREECTL_API void tc_feedforward(const tc_model *model, tc_data *data, const st_base *base, const double *q,
                                const double *qd, const double *qdd, double ff[6]);

/* Non-negative least squares min |B x - b|, x >= 0 (Lawson-Hanson), B m x n row-major, m <= 6,
 * n <= TC_MAX_COLS. Returns the iterations, or -1 if n or m is out of range. */
TREECTL_API int tc_nnls(const double *B, int m, int n, const double *b, double *x);

/* Thrusts and wheel torques for the base-frame wrench (F0, T0 about the base frame origin); wheel_ok
 * (n_wheel flags, the plant's wheel.ok[k]: wheel k works while its flag >= 0.5, a NaN one counts as failed;
 * NULL: all work): the wheels the torque goes to, a failed one gets 0; tau_thr (may be NULL): the
 * thrusters' torque. */
TREECTL_API void tc_allocate(const tc_model *model, const double F0[3], const double T0[3], const double *wheel_ok,
                             double *thrust, double *wheel_tau, double tau_thr[3]);

/* One control step at t: x[12] = [r, euler (X-Y-Z), v, w] of the base frame origin (inertial), q_meas and
 * qd_meas the measured coordinates (read only for torque joints; may be NULL without them), wheel_ok the
 * wheel flags (tc_allocate's; NULL: all work). */
TREECTL_API void tc_step(const tc_model *model, tc_data *data, double t, const double x[12], const double *q_meas,
                         const double *qd_meas, const double *wheel_ok, tc_outputs *out);

#endif
