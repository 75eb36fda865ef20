/*
 * satctl: numerics of the base controller of the combined system, on the
 * dynamics core satdyn (satdyn.h). Shared by the native controller FMU
 * (BaseControllerC*.fmu) and, through the ctypes binding
 * controller/ccontroller.py, the pythonfmu controller FMUs, so that a result
 * never depends on which controller FMU ran.
 *
 * What it computes (the Python references in controller/ say the same in numpy):
 *   - planning (controller/planning.py): the target's quintic transposition
 *     (paper Eq. 16-17), the desired tips of both arms, inverse kinematics of
 *     both arms at every sample of the control period (controller/ik.py), rates
 *     and accelerations by central differences;
 *   - one control step (controller/base_controller.py): the joint command
 *     at t (the plan, arm.tracking = 0), or at t + arm.lead control periods
 *     solved again for the measured base pose carried forward to then
 *     (arm.tracking = 1; controller/tracking.py); the measured base state
 *     (sensor: white noise, bias, delay; controller/sensor.py) and, with
 *     ff.base_accel = 1, its acceleration estimated from filtered differences;
 *     the Newton-Euler feedforward of the internal (perturbed) model (Eq. 20)
 *     and its limiter (Eq. 30), FF+PD (Eq. 21-22), PD or Backstepping (position
 *     linear, attitude on the nonlinear Euler-angle kinematics;
 *     controller/laws.py), the rotation into the base frame and the thruster /
 *     wheel allocation around the failed wheel, set or reported by the plant's
 *     wheel.ok flags (Eq. 23-29, controller/allocation.py), the planned target
 *     pose the joint command is for.
 *
 * Pure C11 + libm; no allocation, no global or static mutable state. As in
 * satdyn, the constant model (satctl_model, built once by satctl_init), the
 * workspace (satctl_data) and the run-time state (satctl_sensor) are kept
 * apart and are plain, fixed-size, pointer-free structs: a host embeds them by
 * value and copies them with memcpy. The plan (the sampled joint angles) is
 * the one variable-size array: the caller owns it (satctl_plan_samples() rows
 * of SAT_NQ doubles) and passes it to satctl_plan and satctl_step.
 *
 * Conventions: those of satdyn.h; SI units and radians; base attitude X-Y-Z
 * Euler angles, target attitude Z-Y-X Euler angles; measured state
 * x[12] = [r(3), euler_xyz(3), v(3), w(3)] (inertial, at the base CoM).
 */
#ifndef SATCTL_H
#define SATCTL_H

#include <stddef.h>
#include <stdint.h>

#include "satdyn.h"

#include "core_api.h"

/* SATCTL_API: the linkage of the public functions (core_api.h; with satdyn, in plant/cdynamics.py's library:
 * SATCTL_BUILD_SHARED, an FMU's unity build: SATCTL_STATIC). */
#ifndef SATCTL_API
#  if defined(SATCTL_BUILD_SHARED)
#    define SATCTL_API CORE_API_EXPORT
#  elif defined(SATCTL_STATIC)
#    define SATCTL_API CORE_API_STATIC
#  else
#    define SATCTL_API
#  endif
#endif

#define SATCTL_NTHR 12            /* thrusters */
#define SATCTL_NWHEEL 4           /* reaction wheels: 3 on the base axes + 1 oblique backup */
#define SATCTL_NMEAS 12           /* measured base state r, euler, v, w */
#define SATCTL_MAX_DELAY 1000     /* largest sensor delay, control periods */
#define SATCTL_MAX_SAMPLES 1000001 /* largest plan: tf / plan.dt <= 1e6 */

/* control laws (FMU parameter `method`) */
enum { SATCTL_FF_PD = 1, SATCTL_PD = 2, SATCTL_BACKSTEPPING = 3 };
/* arm tracking (arm.tracking): the joints follow the plan made for the desired base pose, or
 * are solved again every step for the measured (predicted) base pose */
enum { SATCTL_TRACK_PLANNED = 0, SATCTL_TRACK_COMPENSATED = 1 };
/* base acceleration in the feedforward (ff.base_accel): zero, or estimated from the measured velocities */
enum { SATCTL_ACCEL_ZERO = 0, SATCTL_ACCEL_ESTIMATED = 1 };
#define SATCTL_MAX_LEAD 100       /* largest arm.lead, control periods */

/* The robot as the controller knows it: the nominal parameter set (the
 * internal model scales its masses and inertias by the settings' errors) and
 * the actuator layout. Filled from plant/reference_model.json. */
typedef struct {
    sat_params model;                              /* nominal robot, as for satdyn */
    double thruster_position[SATCTL_NTHR][3];      /* base frame, from the base CoM (m) */
    double thruster_direction[SATCTL_NTHR][3];     /* unit force directions, base frame */
    int32_t thruster_pair[3][2];                   /* firing pair per base axis x0, y0, z0 (1-based numbers) */
    double wheel_axis[SATCTL_NWHEEL][3];           /* unit spin axes, base frame */
    double q_initial[SAT_NQ];                      /* initial joint angles: rest posture and first warm start */
    double joint_limit[SAT_NQ];                    /* |q_i| bound (rad) */
    double monitoring_frame_position[3];           /* Arm-b's monitoring frame in the target frame */
    double monitoring_frame_euler_zyx[3];
} satctl_robot;

/* Every controller parameter (the FMU's parameters; names in comments). */
typedef struct {
    int32_t method;                                /* method: 1 FF+PD, 2 PD, 3 Backstepping */
    double kp_bar_p, kd_bar_p;                     /* gain.pos.kp_bar, gain.pos.kd_bar */
    double kp_bar_o, kd_bar_o;                     /* gain.att.kp_bar, gain.att.kd_bar */
    double c1_p, c2_p, c1_o, c2_o;                 /* backstepping.c1_p, c2_p, c1_o, c2_o */
    double uncertainty;                            /* model.uncertainty, 0 <= u < 1 */
    int32_t wheel_failed;                          /* wheel.failed: 0 none, 1..3 */
    double ff_limit_F, ff_limit_T;                 /* ff.limit_F, ff.limit_T */
    double plan_dt;                                /* plan.dt: control period / plan sample period */
    double tf;                                     /* mission.tf */
    double target0_r[3], target0_euler[3];         /* mission.target0.r, mission.target0.euler (Z-Y-X) */
    double targetf_r[3], targetf_euler[3];         /* mission.targetf.r, mission.targetf.euler */
    double base_des_r[3], base_des_euler[3];       /* base_des.r, base_des.euler (X-Y-Z) */
    /* model.<body>.mass_error / inertia_error, relative, > -1 */
    double base_mass_error, base_inertia_error;
    double arm_a_mass_error[SAT_NA], arm_a_inertia_error[SAT_NA];
    double target_mass_error, target_inertia_error;
    double arm_b_cross_mass_error, arm_b_cross_inertia_error;
    double arm_b_link_mass_error, arm_b_link_inertia_error;
    double arm_b_camera_mass_error, arm_b_camera_inertia_error;
    /* sensor.{r,euler,v,w}_std[3] and _bias[3], in the order of x[12] */
    double sensor_std[SATCTL_NMEAS];
    double sensor_bias[SATCTL_NMEAS];
    int32_t sensor_delay;                          /* sensor.delay, 0..SATCTL_MAX_DELAY control periods */
    int32_t sensor_seed;                           /* sensor.seed, 0..2^31-1 */
    int32_t arm_tracking;                          /* arm.tracking: SATCTL_TRACK_PLANNED or SATCTL_TRACK_COMPENSATED */
    int32_t arm_lead;                              /* arm.lead: control periods the joint command leads t (compensated) */
    int32_t ff_base_accel;                         /* ff.base_accel: SATCTL_ACCEL_ZERO or SATCTL_ACCEL_ESTIMATED */
    double ff_accel_tau;                           /* ff.accel_tau: time constant of the acceleration filter (s) */
} satctl_settings;

/* What one step computes (the FMU's outputs). */
typedef struct {
    double thrust[SATCTL_NTHR];        /* thruster.F */
    double wheel_tau[SATCTL_NWHEEL];   /* wheel.tau */
    double q[SAT_NQ], qd[SAT_NQ], qdd[SAT_NQ];   /* planned joint motion: armA 1..7, armB 1..10 */
    double cmd[6];                     /* [F_c; T_c] commanded, inertial (cmd.F, cmd.T) */
    double ff[6];                      /* [F_ff; T_ff] after the limiter (ff.F, ff.T) */
    double target[6];                  /* planned target [x, y, z, psi, theta, phi] (target_des.r, .euler) */
} satctl_outputs;

/* The random generator of the sensor noise: xoshiro256++ seeded through
 * splitmix64; standard normals by Box-Muller in pairs (controller/sensor.py
 * reproduces it bit for bit). */
typedef struct {
    uint64_t s[4];
} satctl_rng;

/* Run-time state of the measurement (part of an FMU state): the sensor's noise stream and delay
 * line, and the estimate of the base acceleration (ff.base_accel = 1). */
typedef struct {
    satctl_rng rng;
    double noise[SATCTL_NMEAS];                    /* the next draw, n_j */
    double history[SATCTL_MAX_DELAY][SATCTL_NMEAS];/* ring buffer of the last `delay` measurements */
    int32_t head;                                  /* index of the oldest entry */
    int32_t count;                                 /* entries held, <= delay */
    int64_t samples;                               /* committed measurements since the reset */
    double rate_prev[6];                           /* measured [v; w] of the last committed step */
    double time_prev;                              /* its time */
    double accel[6];                               /* filtered estimate [a; alpha] (inertial) */
    int32_t rates_held;                            /* rate_prev holds a measurement */
} satctl_sensor;

/* The constant model: settings, internal model, gains, allocation, mission.
 * Fields private to satctl.c. */
typedef struct {
    satctl_settings settings;
    sat_model internal;                /* the controller's (perturbed) model; exact geometry */
    size_t n_samples;                  /* plan rows */
    int32_t sensor_on;                 /* any noise, bias or delay */
    int32_t noisy;                     /* any std != 0 */
    double gain_e[6][6];               /* u = -(ff + gain_e e + gain_de de): Kp_p, Kp_o blocks */
    double gain_de[6][6];              /* Kd_p, Kd_o blocks */
    double inertia_b[9];               /* nominal base inertia J_b (Backstepping's M) */
    double pose_des[6];                /* base_des.r, base_des.euler */
    double base_des_R[9];
    double ff_limit[6];
    double X0[6], dX[6];               /* target at 0, final - initial */
    double R_t7[9], p_t7[3];           /* Arm-a frame {7} in the target frame */
    double R_tm[9], p_tm[3];           /* Arm-b monitoring frame in the target frame */
    double q_rest[SAT_NQ];
    double joint_limit[SAT_NQ];
    int32_t pair_plus[3], pair_minus[3];   /* 0-based thruster index firing along +k / -k */
    double lever[SATCTL_NTHR][3];      /* r_i x u_i (Eq. 26) */
    int32_t working[4][3];             /* per failed wheel 0 (none) .. 3: the 0-based working wheels */
    double wheel_map[4][9];            /* wheel.tau(working) = wheel_map tau_RW (row-major), per failed wheel */
    int32_t backup_ok[4];              /* that failure case has a working allocation (its axes span 3-D) */
    int32_t stateful;                  /* the run-time state is used (sensor_on or an acceleration estimate) */
} satctl_model;

/* Workspace. */
typedef struct {
    sat_data dyn;
} satctl_data;

SATCTL_API size_t satctl_model_size(void);
SATCTL_API size_t satctl_data_size(void);
SATCTL_API size_t satctl_sensor_size(void);
SATCTL_API size_t satctl_robot_size(void);
SATCTL_API size_t satctl_settings_size(void);

/* Validates the settings and builds the model (internal model, gains,
 * allocation, mission). Returns 0 on success, else non-zero with a message
 * naming the FMU variable and its value, e.g.
 * "method = 7: unknown control law; choose 1 (FF+PD), 2 (PD), 3 (Backstepping)". */
SATCTL_API int satctl_init(satctl_model *model, const satctl_robot *robot, const satctl_settings *settings,
                           char *msg, size_t msg_len);

/* Rows of the plan: K + 1 samples at k plan.dt, K plan.dt the first sample at or after tf. */
SATCTL_API size_t satctl_plan_samples(const satctl_model *model);

/* Plans both arms (q_plan: n rows of SAT_NQ, n = satctl_plan_samples). Returns 0, or
 * non-zero with a message (unreachable pose, singular arm, joint beyond its limit).
 * iterations (may be NULL): Gauss-Newton iterations of both arms over the path. */
SATCTL_API int satctl_plan(const satctl_model *model, satctl_data *data, double *q_plan, size_t n,
                           long *iterations, char *msg, size_t msg_len);

/* The joint angles of both arms for one target pose X = [x, y, z, psi, theta, phi],
 * Newton iterations from `guess` (controller/ik.py DualArmIK.solve_pose). */
SATCTL_API int satctl_solve_pose(const satctl_model *model, satctl_data *data, const double X[6],
                                 const double guess[SAT_NQ], double q[SAT_NQ], long *iterations,
                                 char *msg, size_t msg_len);

/* Planned joint motion at t (linear between samples; the arms rest outside the plan). */
SATCTL_API void satctl_joints_at(const satctl_model *model, const double *q_plan, double t,
                                 double q[SAT_NQ], double qd[SAT_NQ], double qdd[SAT_NQ]);

/* s(tau), ds/dtau, d2s/dtau2 of the quintic (Eq. 16-17), clamped outside [0, 1]. */
SATCTL_API void satctl_quintic(double tau, double s[3]);

/* Feedforward before the limiter: the arms' wrench on the base (Eq. 20) from the internal model,
 * the base moving with `base` (pose, twist) at acceleration accel = [a; alpha] (NULL: zero). */
SATCTL_API void satctl_feedforward(const satctl_model *model, satctl_data *data, const sat_base *base,
                                   const double accel[6], const double q[SAT_NQ], const double qd[SAT_NQ],
                                   const double qdd[SAT_NQ], double ff[6]);

/* Commanded inertial wrench u = -(ff_limited + G [e_p; e_o; de_p; de_o]) of the model's law. */
SATCTL_API void satctl_law(const satctl_model *model, const double errors[12], const double ff_limited[6],
                           double u[6]);

/* Thrusts and wheel motor torques for the body-frame wrench (F0, T0) with wheel `failed` (0: none,
 * 1..3: that wheel, the backup wheel 4 takes over) out of use; returns tau_thr (Eq. 26) if not NULL.
 * A `failed` out of 0..3, or one whose working wheels do not span 3-D, allocates as wheel.failed. */
SATCTL_API void satctl_allocate(const satctl_model *model, int failed, const double F0[3], const double T0[3],
                                double thrust[SATCTL_NTHR], double wheel_tau[SATCTL_NWHEEL], double tau_thr[3]);

/* The wheel the step allocates around: wheel.failed if set, else the first of wheels 1..3 whose
 * wheel_ok[k] < 0.5 (wheel_ok: the plant's wheel.ok[1..4] flags, 1 = working; NULL = all working). */
SATCTL_API int satctl_failed_wheel(const satctl_model *model, const double wheel_ok[SATCTL_NWHEEL]);

/* Backstepping attitude torque (inertial, about the base CoM) on the nonlinear attitude kinematics:
 * w = E(euler) d(euler)/dt (X-Y-Z Euler angles), M = R J_b R^T; controller/README.md derives it. */
SATCTL_API void satctl_backstepping_torque(const satctl_model *model, const double euler[3], const double w[3],
                                           double T[3]);

/* The sensor back at the start of the run: fresh stream from sensor.seed, empty delay line. */
SATCTL_API void satctl_sensor_reset(const satctl_model *model, satctl_sensor *sensor);

/* The measurement the law uses from the true state x; commit = 0 gives the same value without
 * advancing the sensor. Without noise, bias and delay `used` is x. */
SATCTL_API void satctl_sensor_measure(const satctl_model *model, satctl_sensor *sensor, const double x[SATCTL_NMEAS],
                                      int commit, double used[SATCTL_NMEAS]);

/* Whether the run-time state is used at all (any noise, bias or delay, or ff.base_accel = 1);
 * without it, `used` is x and the sensor state is never read or written (the pointer may then be NULL). */
SATCTL_API int satctl_sensor_active(const satctl_model *model);

/* Checks that a sensor state (e.g. restored from an FMU state's bytes) fits the model: delay
 * line indices within sensor.delay, finite noise, a non-zero generator state. Returns 0 if it
 * does, else non-zero with a message. satctl_sensor_measure trusts its state: check a state of
 * unknown origin with this first. */
SATCTL_API int satctl_sensor_check(const satctl_model *model, const satctl_sensor *sensor, char *msg, size_t msg_len);

/* One control step at time t from the plant's outputs x and wheel flags wheel_ok (NULL: all
 * working; see the file comment). Returns 0, or, with arm.tracking = 1, the number of arms (1, 2)
 * whose joints could not be solved for the measured base pose at this step: those follow the plan. */
SATCTL_API int satctl_step(const satctl_model *model, satctl_data *data, const double *q_plan,
                           satctl_sensor *sensor, double t, const double x[SATCTL_NMEAS],
                           const double wheel_ok[SATCTL_NWHEEL], int commit, satctl_outputs *out);

/* Rotation vector (axis * angle, inertial axes) taking R_desired to R_actual: the IK's orientation
 * residual (plant/rotations.py rotation_error). */
SATCTL_API void satctl_rotation_error(const double R_actual[9], const double R_desired[9], double out[3]);

/* The random generator on its own (for the Python reference and the tests). */
SATCTL_API void satctl_rng_seed(satctl_rng *rng, uint64_t seed);
SATCTL_API uint64_t satctl_rng_next(satctl_rng *rng);
SATCTL_API void satctl_rng_normals(satctl_rng *rng, double *z, size_t n);   /* n even */

#endif
