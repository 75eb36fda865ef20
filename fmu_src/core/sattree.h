/*
 * sattree: the general dynamics core of a free-floating tree robot (issue 16).
 *
 * The robot is the description of plant/robot.py, field for field: links[0] the
 * floating base, joints[k] moves links[k + 1] (its parent link comes before it),
 * URDF conventions child = parent * origin * motion(q) with motion a rotation by q
 * about a unit axis of the joint frame (revolute; URDF's continuous too) or a
 * translation by q along it (prismatic); a mimic joint follows an independent
 * joint, q = multiplier * q_source + offset; every independent joint is
 * "prescribed" (its acceleration is an input) or "torque" (its generalized force
 * is); named frames are fixed in links.
 *
 * Pure C11 + libm, no dependencies, no FMI, no global mutable state. As satdyn
 * (satdyn.h), the constant model (st_model, built once from st_params) and the
 * workspace (st_data) are kept apart; no function allocates. Both are plain,
 * fixed-size, pointer-free structs (a host can embed them by value and copy them
 * with memcpy); their fields are private to the core.
 *
 * Capacity: ST_MAX_JOINTS joints (ST_MAX_JOINTS + 1 links), ST_MAX_FRAMES named
 * frames and ST_MAX_TORQUE torque-driven coordinates, each overridable with -D (a
 * generated FMU sizes them exactly; ST_MAX_TORQUE sizes the largest workspace array).
 *
 * Conventions (SI, radians; row-major double[9] 3x3 matrices):
 *   - base = st_base {r, R, v, w}: the origin of the base (root link) frame, its
 *     rotation base -> inertial, the velocity of that origin and the angular
 *     velocity, all inertial (the layout of satdyn's sat_base; but here the point
 *     is the base frame's origin, not necessarily the base CoM);
 *   - joint coordinates q[n_q], qd[n_q]: the independent joints, in joint order;
 *   - input u[n_q]: per coordinate, its acceleration (prescribed) or its
 *     generalized force (torque joint: N m revolute, N prismatic);
 *   - acc[6] = [a; alpha]: linear acceleration of the base frame origin and
 *     angular acceleration of the base, inertial;
 *   - a wrench is [F; T], inertial axes, the moment about the base frame origin;
 *   - h_wheels: spin momentum of the wheels relative to the base, base frame: the
 *     base receives the gyroscopic torque -w x (R h_wheels) and the wheels'
 *     momentum counts in L (as satdyn);
 *   - link frames: index 0..n_joints (link i); named frames: index n_joints + 1 + j.
 *
 * Files: sattree_model.c (st_model_init: checks, per-joint constants), sattree.c
 * (kinematics and dynamics), on spatial.h (algebra) and core_msg.h (messages).
 * The Python binding is plant/ctree.py.
 */
#ifndef SATTREE_H
#define SATTREE_H

#include <stddef.h>

#include "core_api.h"

/* SATTREE_API: the linkage of the public functions (core_api.h; plant/ctree.py's library:
 * SATTREE_BUILD_SHARED, an FMU's unity build: SATTREE_STATIC). */
#ifndef SATTREE_API
#  if defined(SATTREE_BUILD_SHARED)
#    define SATTREE_API CORE_API_EXPORT
#  elif defined(SATTREE_STATIC)
#    define SATTREE_API CORE_API_STATIC
#  else
#    define SATTREE_API
#  endif
#endif

#ifndef ST_MAX_JOINTS
#  define ST_MAX_JOINTS 128
#endif
#ifndef ST_MAX_FRAMES
#  define ST_MAX_FRAMES 32
#endif
#ifndef ST_MAX_TORQUE            /* torque coordinates (sizes the CRBA route's matrix) */
#  define ST_MAX_TORQUE ST_MAX_JOINTS
#endif
#define ST_MAX_LINKS (ST_MAX_JOINTS + 1)

/* joint types (URDF's continuous is ST_REVOLUTE) */
enum { ST_REVOLUTE = 0, ST_PRISMATIC = 1 };
/* modes of an independent joint */
enum { ST_PRESCRIBED = 0, ST_TORQUE = 1 };
/* forward-dynamics methods (st_forward_dynamics_method) */
enum {
    ST_AUTO = 0,   /* ST_RNEA when every joint is prescribed, else ST_ABA, or ST_CRBA when needed */
    ST_RNEA = 1,   /* all prescribed: one Newton-Euler sweep (bias and composite inertia), a 6x6 solve */
    ST_ABA = 2,    /* hybrid articulated-body algorithm, O(n); not with mimic followers of torque joints */
    ST_CRBA = 3    /* reduced composite-rigid-body route: G^T M G x = G^T (tau - c), O(n^2); always applies */
};

/* A rigid body: mass, CoM in its link frame, inertia about the CoM in its link frame. */
typedef struct {
    double mass;
    double com[3];
    double inertia[9];
} st_body;

/* One joint and the link it moves (plant/robot.py Joint + Link). */
typedef struct {
    int parent;               /* link index, 0 <= parent <= k for joints[k] */
    int type;                 /* ST_REVOLUTE or ST_PRISMATIC */
    int mode;                 /* ST_PRESCRIBED or ST_TORQUE (a mimic joint takes its source's) */
    int mimic_source;         /* -1: independent; else the index of the independent joint it follows */
    double mimic_multiplier;  /* q = multiplier * q_source + offset */
    double mimic_offset;
    double origin_R[9];       /* joint frame in the parent link frame */
    double origin_p[3];
    double axis[3];           /* unit (normalised by st_model_init), joint frame */
    st_body child;            /* the body of link k + 1 */
} st_joint_params;

/* A named frame fixed in a link. */
typedef struct {
    int link;
    double R[9];              /* frame -> link */
    double p[3];              /* origin in the link frame */
} st_frame_params;

/* The raw description (plant/ctree.py fills it from a Robot). */
typedef struct {
    int n_joints;
    int n_frames;
    st_body base;
    st_joint_params joint[ST_MAX_JOINTS];
    st_frame_params frame[ST_MAX_FRAMES];
} st_params;

typedef struct {
    double r[3];      /* base frame origin */
    double R[9];      /* base rotation, base -> inertial */
    double v[3];      /* velocity of the base frame origin */
    double w[3];      /* base angular velocity */
} st_base;

/* ---- the model (private; built by st_model_init) ---- */

/* The core works in each link's principal frame (its link frame rotated by the body's principal axes Q:
 * the inertia about the CoM is diagonal there); the joint constants below map principal frame to
 * principal frame. */
typedef struct {
    int parent, type, coord;  /* coord: index into q of the coordinate it follows */
    int own_trig;             /* 0: cos/sin of q[coord] shared (independent, or multiplier 1, offset 0) */
    double mult, offset;
    double oaxis[3];          /* the axis in the parent's principal frame */
    double origin_p[3];       /* joint origin in the parent's principal frame */
    /* child principal frame -> parent principal frame, cos q Ra + sin q Rb + Rc: revolute
     * Q_p^T origin_R Rot(axis, q) Q (Rodrigues' formula); prismatic Ra = Rb = 0, Rc = Q_p^T origin_R Q */
    double Ra[9], Rb[9], Rc[9];
} st_joint;

typedef struct {
    double mass, com[3];      /* com: principal frame */
    double moments[3];        /* principal moments of inertia about the CoM */
} st_rigid;

struct st_model {
    int n_joints, n_links, n_q, n_frames;
    int n_torque;                  /* torque coordinates */
    int crba_only;                 /* a torque coordinate has mimic followers: ABA does not apply */
    int subtree_torque[ST_MAX_LINKS];  /* the joint moving link i or one below it is torque-driven */
    double total_mass;
    int coord_joint[ST_MAX_JOINTS];    /* the independent joint of each coordinate */
    int coord_mode[ST_MAX_JOINTS];
    st_rigid body[ST_MAX_LINKS];
    double principal[ST_MAX_LINKS][9];   /* each link's principal frame -> its link frame */
    st_joint joint[ST_MAX_JOINTS];
    st_frame_params frame[ST_MAX_FRAMES];   /* R, p in the link's principal frame */
};

/* ---- the workspace (private) ---- */

typedef struct {
    double R[9];      /* the link's principal frame -> inertial */
    double p[3];      /* link frame origin from the base origin, inertial axes */
    double z[3];      /* joint axis, inertial */
    double w[3], wd[3], a[3];   /* angular velocity, acceleration, acceleration of the origin */
    double c[3];      /* CoM from the base origin */
} st_link_state;

struct st_data {
    double reaction[6];                   /* joints' wrench on the base at the computed acceleration */
    double H[36];                         /* composite inertia about the base origin, inertial axes */
    st_link_state link[ST_MAX_LINKS];
    double S[ST_MAX_LINKS][6];            /* motion subspace [w; v at the base origin] */
    double V[ST_MAX_LINKS][6];            /* spatial velocity */
    double A[ST_MAX_LINKS][6];            /* spatial acceleration (bias, then full) */
    double F[ST_MAX_LINKS][6];            /* spatial force / articulated bias */
    double IA[ST_MAX_LINKS][36];          /* articulated (ABA) or composite (CRBA) inertia */
    double U[ST_MAX_LINKS][6];
    double Dinv[ST_MAX_LINKS], uu[ST_MAX_LINKS];
    double M[(6 + ST_MAX_TORQUE) * (6 + ST_MAX_TORQUE)];   /* CRBA: reduced mass matrix */
    double rhs[6 + ST_MAX_TORQUE];
    int unknown[ST_MAX_JOINTS];           /* CRBA: row of each torque coordinate (-1: prescribed) */
};

typedef struct st_model st_model;
typedef struct st_data st_data;

SATTREE_API size_t st_model_size(void);
SATTREE_API size_t st_data_size(void);
SATTREE_API size_t st_params_size(void);   /* lets a binding check its copy of st_params */

/* Builds the model. Returns 0 on success; otherwise non-zero and writes a message
 * naming the element (joint[k], link[i], frame[j]: indices; the binding maps them to
 * names) into msg (msg_len bytes, always NUL-terminated; msg may be NULL).
 * Checks: counts within capacity (joints, frames, torque coordinates), every number
 * finite, masses > 0, inertias symmetric, positive definite and obeying the triangle
 * inequality, axes non-zero (then normalised), origin and frame rotations orthonormal
 * with det +1, parents topological, mimic sources independent joints, types and modes
 * valid, frame links valid. */
SATTREE_API int st_model_init(st_model *model, const st_params *params, char *msg, size_t msg_len);

SATTREE_API int st_model_n_q(const st_model *model);
SATTREE_API double st_model_total_mass(const st_model *model);

/* Base and joint forward dynamics (method ST_AUTO). acc[6] = [a; alpha] of the base
 * frame origin (inertial); qdd[n_q] every coordinate's acceleration (prescribed ones
 * copied from u). q, u and qdd must be given; wrench_ext (on the base, about its frame
 * origin) and h_wheels may be NULL (zero); qd NULL: joints at rest. Leaves
 * st_data_reaction and st_data_H. */
SATTREE_API void st_forward_dynamics(const st_model *model, st_data *data, const st_base *base, const double *q,
                                     const double *qd, const double *u, const double wrench_ext[6],
                                     const double h_wheels[3], double acc[6], double *qdd);

/* The same with a chosen method (ST_AUTO, ST_RNEA, ST_ABA, ST_CRBA). Returns 0, or
 * non-zero (outputs untouched) if the method does not apply: ST_RNEA with a torque
 * joint, ST_ABA with mimic followers of a torque joint, an unknown method. */
SATTREE_API int st_forward_dynamics_method(const st_model *model, st_data *data, const st_base *base,
                                           const double *q, const double *qd, const double *u,
                                           const double wrench_ext[6], const double h_wheels[3], double acc[6],
                                           double *qdd, int method);

/* Results of the last forward-dynamics call: the wrench [F; T] of the joints on the
 * base (about its frame origin) at the computed motion, and the composite (joints
 * locked) inertia of the whole system about the base origin, inertial axes
 * (row-major 6x6, maps [a; alpha] to [F; T]). */
SATTREE_API const double *st_data_reaction(const st_data *data);
SATTREE_API const double *st_data_H(const st_data *data);

/* The joints' wrench [F; T] on the base (about its frame origin, inertial) for a given base motion: the base
 * state and its acceleration acc[6] = [a; alpha] of the frame origin (NULL: zero), every coordinate's
 * acceleration qdd (a torque joint's too: the joint motion is given), qd NULL: at rest. The feedforward of a
 * controller (the reaction its commanded motion exerts). Overwrites the workspace (st_data_reaction and st_data_H
 * are then those of the motion at the base acceleration the joints alone would cause). */
SATTREE_API void st_reaction_wrench(const st_model *model, st_data *data, const st_base *base, const double acc[6],
                                    const double *q, const double *qd, const double *qdd, double wrench[6]);

/* Total linear momentum P and angular momentum L about the inertial origin (wheels
 * included; h_wheels and qd may be NULL). */
SATTREE_API void st_momentum(const st_model *model, st_data *data, const st_base *base, const double *q,
                             const double *qd, const double h_wheels[3], double P[3], double L[3]);

/* System centre of mass (inertial; only r and R of the base are used). */
SATTREE_API void st_center_of_mass(const st_model *model, st_data *data, const st_base *base, const double *q,
                                   double com[3]);

/* Inertial pose of a link frame (index 0..n_joints) or a named frame (n_joints + 1 + j):
 * origin p and rotation R (frame -> inertial). Returns 0, or non-zero for a bad index. */
SATTREE_API int st_frame_pose(const st_model *model, st_data *data, const st_base *base, const double *q,
                              int frame, double p[3], double R[9]);

/* st_momentum, st_center_of_mass and st_frame_pose of n_frames frames (indices frames[], poses into p[3 n_frames]
 * and R[9 n_frames]) in one kinematics pass, bit for bit the separate calls (the plant FMUs' outputs). Returns 0,
 * or non-zero for a bad index (outputs untouched). qd and h_wheels may be NULL. */
SATTREE_API int st_outputs(const st_model *model, st_data *data, const st_base *base, const double *q,
                           const double *qd, const double h_wheels[3], double P[3], double L[3], double com[3],
                           int n_frames, const int *frames, double *p, double *R);

/* The same pose and the frame's geometric Jacobian J (row-major 6 x n_q: rows the linear velocity of its origin
 * and its angular velocity, inertial; columns the joint coordinates, base held fixed; a mimic joint's column
 * adds, times its multiplier, to its source's coordinate; zero for the joints off the frame's chain). Returns
 * 0, or non-zero for a bad index (outputs untouched). */
SATTREE_API int st_frame_jacobian(const st_model *model, st_data *data, const st_base *base, const double *q,
                                  int frame, double p[3], double R[9], double *J);

#endif
