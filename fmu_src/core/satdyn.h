/*
 * satdyn: dynamics core of the combined system (free-floating base, 7-DoF
 * Arm-a holding the captured target, 5-segment serpentine Arm-b).
 *
 * Pure C11, no dependencies, no FMI, no global mutable state. As in
 * Pinocchio, the constant model (sat_model, built once from sat_params) and
 * the workspace (sat_data) are kept apart; no function allocates.
 *
 * Conventions (docs/reference-model.md §1, and plant/ in Python):
 *   - all matrices are row-major double[9] (3x3) or double[36] (6x6);
 *   - all vectors of the base motion are inertial, at the base CoM;
 *   - base attitude: rotation matrix R (body -> inertial);
 *   - active joints q[17] = Arm-a q1..q7, Arm-b p1,y1,...,p5,y5;
 *     Arm-b row (segment s, UJ j): pitch = q[7+2s], yaw = q[8+2s];
 *   - standard D-H: T = Rz(q+offset) Tz(d) Tx(a) Rx(alpha), angles in rad;
 *   - a wrench is [F(3); T(3)], the moment about the base CoM;
 *   - h_wheels: spin momentum of the wheels relative to the base, base frame;
 *     the base receives the gyroscopic torque -w x (R h_wheels).
 *
 * This header is the contract between the core, the plant FMU's model file
 * and the Python binding (plant/cdynamics.py). The core's files:
 *   - satdyn_model.c: sat_model_init (checks the parameters, builds the model);
 *   - satdyn.c: kinematics and the Newton-Euler dynamics on a model;
 *   - spatial.h: the 3-vector / 3x3 / rigid-body algebra both use (and satctl.c).
 *   - core_msg.h: the message a failed check writes (also satctl.c's);
 *   - core_check.h: the parameter checks (finite numbers, bodies; also sattree_model.c's);
 *   - core_api.h: the linkage of the public functions (every core's).
 */
#ifndef SATDYN_H
#define SATDYN_H

#include <stddef.h>

#include "core_api.h"

/* SATDYN_API: the linkage of the public functions (core_api.h; the shared library plant/cdynamics.py loads:
 * SATDYN_BUILD_SHARED, an FMU's unity build: SATDYN_STATIC). */
#ifndef SATDYN_API
#  if defined(SATDYN_BUILD_SHARED)
#    define SATDYN_API CORE_API_EXPORT
#  elif defined(SATDYN_STATIC)
#    define SATDYN_API CORE_API_STATIC
#  else
#    define SATDYN_API
#  endif
#endif

#define SAT_NA 7             /* Arm-a joints */
#define SAT_NB 10            /* Arm-b active joints (pitch, yaw per segment) */
#define SAT_NQ (SAT_NA + SAT_NB)
#define SAT_NB_SEG 5         /* Arm-b segments */
#define SAT_NB_UJ 6          /* universal joints per segment */
#define SAT_NB_ROWS (2 * SAT_NB_SEG * SAT_NB_UJ)

typedef struct {
    double mass;
    double com[3];      /* in the body's frame */
    double inertia[9];  /* about the CoM, in the body's frame */
} sat_body;

typedef struct {
    double a, alpha, d, theta_offset;
} sat_dh;

/* The raw parameters: exactly the model part of plant/reference_model.json (SI, radians). */
typedef struct {
    sat_body base;
    double arm_a_mount_position[3];
    double arm_a_mount_euler_xyz[3];
    sat_dh arm_a_dh[SAT_NA];
    sat_body arm_a_link[SAT_NA];
    double arm_b_mount_position[3];
    double arm_b_mount_euler_xyz[3];
    sat_dh arm_b_pitch_row;
    sat_dh arm_b_yaw_row;
    sat_body arm_b_cross;       /* on every pitch row's frame */
    sat_body arm_b_link;        /* on every yaw row's frame */
    sat_body arm_b_camera;      /* on the last yaw row's frame, merged into the last link */
    double monitoring_point[3]; /* in Arm-b's last frame */
    sat_body target;            /* com ignored: the target frame is at its centroid */
    double target_centroid_in_frame7[3];
    double target_euler_xyz_in_frame7[3];
} sat_params;

typedef struct {
    double r[3];      /* base CoM position */
    double R[9];      /* base rotation, body -> inertial */
    double v[3];      /* base CoM velocity */
    double w[3];      /* base angular velocity */
} sat_base;

/* ------------------------------------------------------------------------
 * Model and Data. Both are plain, fixed-size and pointer-free, so a host (the
 * plant FMU) can embed them by value in its own state and copy them with
 * memcpy. Treat their fields as private to the core (satdyn_model.c builds the
 * model, satdyn.c runs the dynamics on it): fill a model only with
 * sat_model_init, read results only through the functions below.
 * ------------------------------------------------------------------------ */

/* One D-H row with the trig of its constant twist precomputed. */
typedef struct {
    double a, d, cos_alpha, sin_alpha, theta_offset;
} sat_row;

/* A rigid body as the algorithms use it, all in the body's frame: mass, CoM,
 * inertia about the CoM, first moment mass*com and inertia about the frame origin. */
typedef struct {
    double mass;
    double com[3];
    double inertia[9];
    double mcom[3];
    double inertia_origin[9];
} sat_rigid;

/* Workspace: one Arm-b universal joint (pitch row + cross, yaw row + link) in
 * the frame {j} of the link before it. The 6 UJs of a segment share it. */
typedef struct {
    double Ru[9];          /* {j+1} -> {j}: R_pitch R_yaw */
    double pu[3];          /* origin of {j+1} in {j} */
    double pc[3];          /* cross-frame origin O_c (on the yaw axis) in {j} */
    double qc[3];          /* O_c -> origin of {j+1} */
    double ky[3];          /* yaw axis */
    double mc, hc[3], Ic[9];   /* cross: mass, first moment and inertia about O_j */
    double ml, hl[3], Il[9];   /* link: mass, first moment and inertia about O_c */
    double mu, hu[3], Iu[9];   /* cross + link locked, about O_j */
    /* link motion relative to the cross (this call's yaw rate and acceleration) */
    double delta[3], kappa[3]; /* k_y yd, k_y ydd */
    double c1[3];              /* delta x h_l */
    double f_rel[3], n_rel[3], N[9];   /* relative wrench: f_rel + 2 w_c x c1, n_rel + N w_c */
    double l_rel[3];           /* relative momentum: P_rel = c1, L_rel about O_j */
    double v_next[3];          /* delta x (O_c -> O_{j+1}) */
    double a_next[3];          /* relative acceleration of O_{j+1} (Coriolis added at run time) */
} sat_uj;

struct sat_model {
    double total_mass;
    sat_rigid base;                 /* com = 0: the base frame is at the base CoM */
    /* Arm-a */
    double arm_a_mount_R[9];        /* base -> Arm-a frame {0} */
    double arm_a_mount_p[3];        /* in the base frame */
    sat_row arm_a_row[SAT_NA];
    sat_rigid arm_a_body[SAT_NA];   /* link 7 already merged with the target (Eq. 18-19) */
    double target_R7[9];            /* target -> frame {7} */
    double target_p7[3];            /* target centroid in frame {7} */
    /* Arm-b */
    double arm_b_mount_R[9];
    double arm_b_mount_p[3];
    sat_row arm_b_pitch, arm_b_yaw;
    sat_rigid arm_b_cross;          /* on every pitch row */
    sat_rigid arm_b_link;           /* on every yaw row but the last */
    sat_rigid arm_b_last;           /* last link merged with the camera */
    double monitoring_point[3];     /* in Arm-b's last frame */
};

struct sat_data {
    double reaction[6];             /* arms' wrench on the base at the computed acceleration */
    double reaction0[6];            /* the same at zero base acceleration */
    double H[36];                   /* composite inertia about the base CoM, inertial axes */
    double H_arms[36];              /* the arms' part of H */
    /* workspace of the recursion */
    sat_uj uj[SAT_NB_SEG];          /* Arm-b segments */
    sat_uj uj_last;                 /* last UJ of the last segment (link merged with the camera) */
    double unit_w[SAT_NB_SEG * SAT_NB_UJ][6];  /* per body (Arm-a) or UJ (Arm-b): inertial wrench or momentum */
};

typedef struct sat_model sat_model;
typedef struct sat_data sat_data;

SATDYN_API size_t sat_model_size(void);
SATDYN_API size_t sat_data_size(void);
SATDYN_API size_t sat_params_size(void);   /* lets a binding check its copy of sat_params */

/* Builds the model from parameters (merges link 7 + target, last link + camera;
 * paper Eq. 18-19). Returns 0 on success; otherwise non-zero and writes a
 * message naming the bad field (e.g. "arm_a_link[3].mass = -1: must be > 0")
 * into msg (msg_len bytes, always NUL-terminated; msg may be NULL).
 * Checks: every number finite, masses > 0, inertias symmetric, positive
 * definite and obeying the triangle inequality of principal moments. */
SATDYN_API int sat_model_init(sat_model *model, const sat_params *params, char *msg, size_t msg_len);

/* Total mass of the combined system. */
SATDYN_API double sat_model_total_mass(const sat_model *model);

/* Base forward dynamics with prescribed joint motion.
 * acc[6] = [a_b; alpha_b] (inertial) such that H acc = wrench_ext - bias.
 * Also leaves in data: the reaction wrench of the arms on the base at that
 * acceleration (sat_data_reaction) and the composite inertia (sat_data_H).
 * wrench_ext and h_wheels may be NULL (zero). In every function of this
 * header, a NULL qd or qdd means joints at rest (zero rates/accelerations). */
SATDYN_API void sat_forward_dynamics(const sat_model *model, sat_data *data, const sat_base *base,
                                     const double q[SAT_NQ], const double qd[SAT_NQ], const double qdd[SAT_NQ],
                                     const double wrench_ext[6], const double h_wheels[3], double acc[6]);

/* Wrench [F; T] both arms exert on the base (paper Eq. 20) for a given base
 * motion including its acceleration acc[6] = [a_b; alpha_b] (NULL: zero). */
SATDYN_API void sat_reaction_wrench(const sat_model *model, sat_data *data, const sat_base *base, const double acc[6],
                                    const double q[SAT_NQ], const double qd[SAT_NQ], const double qdd[SAT_NQ],
                                    double wrench[6]);

/* Composite (joints locked) inertia of the whole system about the base CoM,
 * inertial axes: maps [a_b; alpha_b] to [F; T]. Needs only R of the base. */
SATDYN_API void sat_composite_inertia(const sat_model *model, sat_data *data, const sat_base *base,
                                      const double q[SAT_NQ], double H[36]);

/* Results of the last sat_forward_dynamics call. */
SATDYN_API const double *sat_data_reaction(const sat_data *data);   /* [6] */
SATDYN_API const double *sat_data_H(const sat_data *data);          /* [36], row-major, about the base CoM */

/* Total linear momentum and angular momentum about the inertial origin (wheels included;
 * h_wheels may be NULL). */
SATDYN_API void sat_momentum(const sat_model *model, sat_data *data, const sat_base *base,
                             const double q[SAT_NQ], const double qd[SAT_NQ], const double h_wheels[3],
                             double P[3], double L[3]);

/* System centre of mass (inertial). */
SATDYN_API void sat_center_of_mass(const sat_model *model, sat_data *data, const sat_base *base,
                                   const double q[SAT_NQ], double com[3]);

/* Target centroid pose (inertial): position and rotation (target -> inertial). */
SATDYN_API void sat_target_pose(const sat_model *model, sat_data *data, const sat_base *base,
                                const double q[SAT_NQ], double p[3], double R[9]);

/* The three above in one call, for a host that reads them all at one state (the plant FMU's outputs):
 * target pose (p_target, R_target) as sat_target_pose, P and L as sat_momentum, com as
 * sat_center_of_mass, bit for bit (each result is computed with the operations of its own call), at
 * about the cost of sat_momentum alone: the joint trig, the Arm-b segment constants and the recursion
 * are shared. qd and h_wheels may be NULL (at rest, zero); every output must be given. */
SATDYN_API void sat_outputs(const sat_model *model, sat_data *data, const sat_base *base, const double q[SAT_NQ],
                            const double qd[SAT_NQ], const double h_wheels[3], double p_target[3],
                            double R_target[9], double P[3], double L[3], double com[3]);

/* Kinematics for inverse kinematics (only r and R of the base are used).
 * Arm-a frame {7} (capture point; z7 = approach axis): position p, rotation R
 * (frame {7} -> inertial) and, if J is not NULL, the 6x7 geometric Jacobian
 * (row-major; rows: linear velocity of the origin of {7}, angular velocity of
 * link 7; columns: q1..q7, base held fixed). Matches plant/kinematics.py
 * arm_a_tip and arm_a_tip_jacobian. */
SATDYN_API void sat_arm_a_tip(const sat_model *model, sat_data *data, const sat_base *base,
                              const double q[SAT_NQ], double p[3], double R[9], double J[6 * SAT_NA]);

/* Arm-b monitoring point (camera optical centre; optical axis = x of R):
 * pose and, if J is not NULL, its 6x10 geometric Jacobian w.r.t. the active
 * joints p1,y1,...,p5,y5 (every passive row's column added to its active one).
 * Matches plant/kinematics.py monitoring_pose and arm_b_tip_jacobian. */
SATDYN_API void sat_arm_b_monitoring(const sat_model *model, sat_data *data, const sat_base *base,
                                     const double q[SAT_NQ], double p[3], double R[9], double J[6 * SAT_NB]);

#endif
