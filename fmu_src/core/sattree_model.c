/*
 * sattree_model.c: the constant model of the tree core, built once from the raw
 * description (st_params) and checked on the way (sattree.h st_model_init). The
 * dynamics that use it are sattree.c's.
 *
 * Checks (naming joint[k], link[i], frame[j]): counts within the capacity, every
 * number finite, bodies physical (core_check.h), types and modes known, parents
 * topological, mimic sources independent joints, axes non-zero, rotations proper.
 * Then each body in its principal frame (the link frame rotated by the principal
 * axes Q of its inertia: the inertia is diagonal there, so carrying it into inertial
 * axes costs half a general congruence), and per joint the constants of the
 * recursion between those frames: its coordinate, whether it shares its
 * coordinate's cos/sin (independent, or mimic with multiplier 1 and offset 0), the
 * axis and origin in the parent's principal frame and the split
 * Q_p^T origin_R Rot(axis, q) Q = cos q Ra + sin q Rb + Rc (Rodrigues' formula).
 * Named frames are stored in their link's principal frame.
 *
 * Pure C11 + libm. No allocation, no global or static mutable state.
 */
#include "sattree.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core_check.h"
#include "core_msg.h"
#include "spatial.h"

/* tolerance of the rotation check (|R^T R - E| elementwise) */
#define ST_ROTATION_TOL 1e-9

static int check_rotation(core_msgbuf *mb, const char *name, const double R[9])
{
    if (core_check_finite(mb, name, R, 9))
        return 1;
    double RtR[9];
    sp_matmul_bt(R, R, RtR);   /* R R^T = E as well for a rotation */
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (fabs(RtR[3 * i + j] - (i == j ? 1.0 : 0.0)) > ST_ROTATION_TOL)
                return core_fail(mb, "%s: not orthonormal (R R^T differs from the identity by %g)", name,
                                 fabs(RtR[3 * i + j] - (i == j ? 1.0 : 0.0)));
    if (!(sp_det3(R) > 0.0))
        return core_fail(mb, "%s: a reflection (det %g), not a rotation", name, sp_det3(R));
    return 0;
}

/* a placement (rotation, origin) named prefix.rname and prefix.pname */
static int check_placement(core_msgbuf *mb, const char *prefix, const char *rname, const double R[9],
                           const char *pname, const double p[3])
{
    char name[64];
    snprintf(name, sizeof name, "%s.%s", prefix, rname);
    if (check_rotation(mb, name, R))
        return 1;
    snprintf(name, sizeof name, "%s.%s", prefix, pname);
    return core_check_finite(mb, name, p, 3);
}

static int check_joint(core_msgbuf *mb, const st_params *p, int k)
{
    const st_joint_params *j = &p->joint[k];
    char name[64];
    if (j->type != ST_REVOLUTE && j->type != ST_PRISMATIC)
        return core_fail(mb, "joint[%d].type = %d: must be %d (revolute) or %d (prismatic)", k, j->type, ST_REVOLUTE,
                         ST_PRISMATIC);
    if (j->parent < 0 || j->parent > k)
        return core_fail(mb, "joint[%d].parent = %d: must be a link before its child link[%d] (0..%d)", k, j->parent,
                         k + 1, k);
    if (j->mimic_source == -1) {
        if (j->mode != ST_PRESCRIBED && j->mode != ST_TORQUE)
            return core_fail(mb, "joint[%d].mode = %d: must be %d (prescribed) or %d (torque)", k, j->mode,
                             ST_PRESCRIBED, ST_TORQUE);
    } else {
        const int s = j->mimic_source;
        if (s < 0 || s >= p->n_joints || s == k)
            return core_fail(mb, "joint[%d].mimic_source = %d: must be another joint (0..%d) or -1", k, s,
                             p->n_joints - 1);
        if (p->joint[s].mimic_source != -1)
            return core_fail(mb, "joint[%d].mimic_source = %d: joint[%d] is itself a mimic joint", k, s, s);
        snprintf(name, sizeof name, "joint[%d].mimic_multiplier", k);
        if (core_check_finite(mb, name, &j->mimic_multiplier, 1))
            return 1;
        snprintf(name, sizeof name, "joint[%d].mimic_offset", k);
        if (core_check_finite(mb, name, &j->mimic_offset, 1))
            return 1;
    }
    snprintf(name, sizeof name, "joint[%d]", k);
    if (check_placement(mb, name, "origin_R", j->origin_R, "origin_p", j->origin_p))
        return 1;
    snprintf(name, sizeof name, "joint[%d].axis", k);
    if (core_check_finite(mb, name, j->axis, 3))
        return 1;
    if (!(sqrt(sp_dot(j->axis, j->axis, 3)) > 1e-12))
        return core_fail(mb, "joint[%d].axis = [%g %g %g]: must be non-zero", k, j->axis[0], j->axis[1], j->axis[2]);
    snprintf(name, sizeof name, "link[%d]", k + 1);
    return core_check_body(mb, name, j->child.mass, j->child.com, j->child.inertia);
}

static int validate(core_msgbuf *mb, const st_params *p)
{
    if (p->n_joints < 0 || p->n_joints > ST_MAX_JOINTS)
        return core_fail(mb, "n_joints = %d: must be 0..%d (ST_MAX_JOINTS)", p->n_joints, ST_MAX_JOINTS);
    if (p->n_frames < 0 || p->n_frames > ST_MAX_FRAMES)
        return core_fail(mb, "n_frames = %d: must be 0..%d (ST_MAX_FRAMES)", p->n_frames, ST_MAX_FRAMES);
    if (core_check_body(mb, "link[0]", p->base.mass, p->base.com, p->base.inertia))
        return 1;
    for (int k = 0; k < p->n_joints; ++k)
        if (check_joint(mb, p, k))
            return 1;
    int n_torque = 0;
    for (int k = 0; k < p->n_joints; ++k)
        n_torque += p->joint[k].mimic_source == -1 && p->joint[k].mode == ST_TORQUE;
    if (n_torque > ST_MAX_TORQUE)
        return core_fail(mb, "%d torque-driven joints: more than %d (ST_MAX_TORQUE)", n_torque, ST_MAX_TORQUE);
    for (int f = 0; f < p->n_frames; ++f) {
        const st_frame_params *fr = &p->frame[f];
        char name[64];
        if (fr->link < 0 || fr->link > p->n_joints)
            return core_fail(mb, "frame[%d].link = %d: must be a link (0..%d)", f, fr->link, p->n_joints);
        snprintf(name, sizeof name, "frame[%d]", f);
        if (check_placement(mb, name, "R", fr->R, "p", fr->p))
            return 1;
    }
    return 0;
}

/* the body in its principal frame */
static void set_rigid(st_rigid *out, double Q[9], const st_body *b)
{
    double I[9];
    for (int i = 0; i < 3; ++i)       /* exactly symmetric */
        for (int j = 0; j < 3; ++j)
            I[3 * i + j] = 0.5 * (b->inertia[3 * i + j] + b->inertia[3 * j + i]);
    sp_sym_eigen(I, out->moments, Q);
    out->mass = b->mass;
    sp_mattvec(Q, b->com, out->com);
}

/* out = Qp^T A Qc */
static void to_principal(const double Qp[9], const double A[9], const double Qc[9], double out[9])
{
    double t[9];
    sp_matmul(A, Qc, t);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            out[3 * r + c] = Qp[r] * t[c] + Qp[3 + r] * t[3 + c] + Qp[6 + r] * t[6 + c];
}

/* joint j between the principal frames of its parent (Qp) and child (Qc) */
static void set_joint(st_joint *out, const st_joint_params *j, int coord, const double Qp[9], const double Qc[9])
{
    out->parent = j->parent;
    out->type = j->type;
    out->coord = coord;
    out->mult = j->mimic_source == -1 ? 1.0 : j->mimic_multiplier;
    out->offset = j->mimic_source == -1 ? 0.0 : j->mimic_offset;
    out->own_trig = !(out->mult == 1.0 && out->offset == 0.0);
    const double n = sqrt(sp_dot(j->axis, j->axis, 3));
    double k[3], t[3];
    for (int i = 0; i < 3; ++i)
        k[i] = j->axis[i] / n;
    sp_mattvec(Qp, j->origin_p, out->origin_p);
    sp_matvec(j->origin_R, k, t);
    sp_mattvec(Qp, t, out->oaxis);
    if (j->type == ST_PRISMATIC) {
        memset(out->Ra, 0, sizeof out->Ra);
        memset(out->Rb, 0, sizeof out->Rb);
        to_principal(Qp, j->origin_R, Qc, out->Rc);
        return;
    }
    /* Rot(k, q) = cos q (E - k k^T) + sin q [k] + k k^T */
    double P[9], K[9], Kk[9], A[9];
    sp_skew(k, K);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            Kk[3 * r + c] = k[r] * k[c];
            P[3 * r + c] = (r == c ? 1.0 : 0.0) - Kk[3 * r + c];
        }
    sp_matmul(j->origin_R, P, A);
    to_principal(Qp, A, Qc, out->Ra);
    sp_matmul(j->origin_R, K, A);
    to_principal(Qp, A, Qc, out->Rb);
    sp_matmul(j->origin_R, Kk, A);
    to_principal(Qp, A, Qc, out->Rc);
}

SATTREE_API size_t st_model_size(void) { return sizeof(st_model); }
SATTREE_API size_t st_data_size(void) { return sizeof(st_data); }
SATTREE_API size_t st_params_size(void) { return sizeof(st_params); }

SATTREE_API int st_model_init(st_model *model, const st_params *p, char *msg, size_t msg_len)
{
    core_msgbuf mb = {msg, msg_len};
    if (msg != NULL && msg_len > 0)
        msg[0] = '\0';
    if (model == NULL || p == NULL)
        return core_fail(&mb, "st_model_init: model and params must not be NULL");
    if (validate(&mb, p))
        return 1;

    memset(model, 0, sizeof *model);
    model->n_joints = p->n_joints;
    model->n_links = p->n_joints + 1;
    model->n_frames = p->n_frames;
    set_rigid(&model->body[0], model->principal[0], &p->base);
    int coord_of[ST_MAX_JOINTS];
    int n_q = 0;
    for (int k = 0; k < p->n_joints; ++k)
        if (p->joint[k].mimic_source == -1) {
            coord_of[k] = n_q;
            model->coord_joint[n_q] = k;
            model->coord_mode[n_q] = p->joint[k].mode;
            model->n_torque += p->joint[k].mode == ST_TORQUE;
            ++n_q;
        }
    model->n_q = n_q;
    double total = p->base.mass;
    for (int k = 0; k < p->n_joints; ++k) {
        set_rigid(&model->body[k + 1], model->principal[k + 1], &p->joint[k].child);
        total += p->joint[k].child.mass;
    }
    for (int k = 0; k < p->n_joints; ++k) {
        const st_joint_params *j = &p->joint[k];
        const int src = j->mimic_source == -1 ? k : j->mimic_source;
        set_joint(&model->joint[k], j, coord_of[src], model->principal[j->parent],
                  model->principal[k + 1]);
        if (j->mimic_source != -1 && p->joint[src].mode == ST_TORQUE)
            model->crba_only = 1;
    }
    model->total_mass = total;
    for (int k = p->n_joints - 1; k >= 0; --k) {     /* children come after their parents */
        const int src = p->joint[k].mimic_source == -1 ? k : p->joint[k].mimic_source;
        model->subtree_torque[k + 1] |= p->joint[src].mode == ST_TORQUE;
        model->subtree_torque[p->joint[k].parent] |= model->subtree_torque[k + 1];
    }
    for (int f = 0; f < p->n_frames; ++f) {
        const st_frame_params *in = &p->frame[f];
        const double *Q = model->principal[in->link];
        const double E[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        model->frame[f].link = in->link;
        to_principal(Q, in->R, E, model->frame[f].R);
        sp_mattvec(Q, in->p, model->frame[f].p);
    }
    return 0;
}

SATTREE_API int st_model_n_q(const st_model *model) { return model->n_q; }
SATTREE_API double st_model_total_mass(const st_model *model) { return model->total_mass; }
