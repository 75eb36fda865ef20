/*
 * sattree_reference.c: the reference combined system as a tree-core description
 * (sattree_reference.h, which see for the conventions): plant/robot.py
 * from_parameters + plant/ctree.py to_st_params in C, on the model sat_model_init
 * builds (its checks, the two lumped bodies of Eq. 18-19, the mount rotations and the
 * rows' trig), so that the FMU's parameter values reach the tree core without Python.
 *
 * Pure C11 + libm. No allocation, no global or static mutable state.
 */
#include "sattree_reference.h"

#include <math.h>
#include <string.h>

#include "core_msg.h"
#include "spatial.h"

/* The constant part C = Tz(d) Tx(a) Rx(alpha) of a D-H row: rotation Rx(alpha), origin (a, 0, d). */
static void row_constant(const sat_row *row, double R[9], double p[3])
{
    const double Rx[9] = {1.0, 0.0, 0.0, 0.0, row->cos_alpha, -row->sin_alpha, 0.0, row->sin_alpha, row->cos_alpha};
    memcpy(R, Rx, sizeof Rx);
    p[0] = row->a;
    p[1] = 0.0;
    p[2] = row->d;
}

/* The chain's walk: C of the previous row (the mount before the first) and the link it ends in. */
typedef struct {
    double R[9], p[3];
    int parent;
} chain_walk;

/* Appends joint k for `row` (its mimic source, -1: independent) moving a link that carries `body` (given
 * in the row's D-H frame {i}), and advances the walk to {i}. */
static void add_row(st_params *out, chain_walk *w, int k, const sat_row *row, const sat_rigid *body, int source)
{
    st_joint_params *j = &out->joint[k];
    const double c = cos(row->theta_offset), s = sin(row->theta_offset);
    const double Rz[9] = {c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0};
    j->parent = w->parent;
    j->type = ST_REVOLUTE;
    j->mode = ST_PRESCRIBED;
    j->mimic_source = source;
    j->mimic_multiplier = 1.0;
    j->mimic_offset = 0.0;
    sp_matmul(w->R, Rz, j->origin_R);                 /* origin = C_prev Rz(offset) */
    memcpy(j->origin_p, w->p, sizeof j->origin_p);
    j->axis[0] = 0.0;
    j->axis[1] = 0.0;
    j->axis[2] = 1.0;
    row_constant(row, w->R, w->p);                     /* {i} = L_i C_i */
    j->child.mass = body->mass;
    sp_matvec(w->R, body->com, j->child.com);          /* the body in L_i */
    for (int i = 0; i < 3; ++i)
        j->child.com[i] += w->p[i];
    sp_congruence(w->R, body->inertia, j->child.inertia);
    w->parent = k + 1;
}

/* A named frame at (R, p) of frame {i} offset by (R_off, p_off) given in {i}. */
static void set_frame(st_frame_params *f, int link, const chain_walk *w, const double R_off[9],
                      const double p_off[3])
{
    f->link = link;
    sp_matmul(w->R, R_off, f->R);
    sp_matvec(w->R, p_off, f->p);
    for (int i = 0; i < 3; ++i)
        f->p[i] += w->p[i];
}

SATTREE_API int st_params_from_reference(const sat_params *reference, st_params *out, char *msg, size_t msg_len)
{
    core_msgbuf mb = {msg, msg_len};
    if (msg != NULL && msg_len > 0)
        msg[0] = '\0';
    if (reference == NULL || out == NULL)
        return core_fail(&mb, "st_params_from_reference: reference and out must not be NULL");
    if (ST_MAX_JOINTS < ST_REF_N_JOINTS || ST_MAX_FRAMES < ST_REF_N_FRAMES)
        return core_fail(&mb, "the reference robot has %d joints and %d frames: more than this tree core holds "
                         "(ST_MAX_JOINTS %d, ST_MAX_FRAMES %d)", ST_REF_N_JOINTS, ST_REF_N_FRAMES, ST_MAX_JOINTS,
                         ST_MAX_FRAMES);
    sat_model m;
    if (sat_model_init(&m, reference, msg, msg_len) != 0)
        return 1;

    memset(out, 0, sizeof *out);
    out->n_joints = ST_REF_N_JOINTS;
    out->n_frames = ST_REF_N_FRAMES;
    out->base.mass = m.base.mass;                      /* its frame at its CoM: com = 0 */
    memcpy(out->base.inertia, m.base.inertia, sizeof out->base.inertia);

    const double eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, zero[3] = {0.0, 0.0, 0.0};
    chain_walk w;
    memcpy(w.R, m.arm_a_mount_R, sizeof w.R);
    memcpy(w.p, m.arm_a_mount_p, sizeof w.p);
    w.parent = 0;
    for (int i = 0; i < SAT_NA; ++i)                   /* arm_a_body[6]: link 7 with the target */
        add_row(out, &w, i, &m.arm_a_row[i], &m.arm_a_body[i], -1);
    set_frame(&out->frame[ST_REF_ARM_A_TIP], SAT_NA, &w, eye, zero);
    set_frame(&out->frame[ST_REF_TARGET], SAT_NA, &w, m.target_R7, m.target_p7);

    memcpy(w.R, m.arm_b_mount_R, sizeof w.R);
    memcpy(w.p, m.arm_b_mount_p, sizeof w.p);
    w.parent = 0;
    int k = SAT_NA;
    for (int s = 0; s < SAT_NB_SEG; ++s) {
        const int first = k;                           /* the segment's first pitch joint */
        for (int j = 0; j < SAT_NB_UJ; ++j) {
            const int last = s == SAT_NB_SEG - 1 && j == SAT_NB_UJ - 1;
            add_row(out, &w, k, &m.arm_b_pitch, &m.arm_b_cross, j == 0 ? -1 : first);
            ++k;
            add_row(out, &w, k, &m.arm_b_yaw, last ? &m.arm_b_last : &m.arm_b_link, j == 0 ? -1 : first + 1);
            ++k;
        }
    }
    set_frame(&out->frame[ST_REF_ARM_B_TIP], ST_REF_N_JOINTS, &w, eye, zero);
    set_frame(&out->frame[ST_REF_ARM_B_MONITORING], ST_REF_N_JOINTS, &w, eye, m.monitoring_point);
    return 0;
}
