/*
 * sattree_model.c: the constant model of the tree core, built once from the raw
 * description (st_params) and checked on the way (sattree.h st_model_init). The
 * dynamics that use it are sattree.c's.
 *
 * Checks (naming joint[k], link[i], frame[j]): counts within the capacity, every
 * number finite, bodies physical (core_check.h), types and modes known, parents
 * topological, mimic sources independent joints, axes non-zero, rotations proper.
 * Then per joint the constants of the recursion: its coordinate, whether it shares
 * its coordinate's cos/sin (independent, or mimic with multiplier 1 and offset 0),
 * the axis in the parent frame and the split origin_R Rot(axis, q) = cos q Ra +
 * sin q Rb + Rc (Rodrigues' formula, premultiplied by origin_R).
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

static void set_rigid(st_rigid *out, const st_body *b)
{
    out->mass = b->mass;
    for (int i = 0; i < 3; ++i) {
        out->com[i] = b->com[i];
        out->mcom[i] = b->mass * b->com[i];
    }
    for (int i = 0; i < 3; ++i)       /* exactly symmetric */
        for (int j = 0; j < 3; ++j)
            out->inertia[3 * i + j] = 0.5 * (b->inertia[3 * i + j] + b->inertia[3 * j + i]);
}

static void set_joint(st_joint *out, const st_joint_params *j, int coord)
{
    out->parent = j->parent;
    out->type = j->type;
    out->coord = coord;
    out->mult = j->mimic_source == -1 ? 1.0 : j->mimic_multiplier;
    out->offset = j->mimic_source == -1 ? 0.0 : j->mimic_offset;
    out->own_trig = !(out->mult == 1.0 && out->offset == 0.0);
    const double n = sqrt(sp_dot(j->axis, j->axis, 3));
    for (int i = 0; i < 3; ++i)
        out->axis[i] = j->axis[i] / n;
    memcpy(out->origin_R, j->origin_R, sizeof out->origin_R);
    memcpy(out->origin_p, j->origin_p, sizeof out->origin_p);
    sp_matvec(j->origin_R, out->axis, out->oaxis);
    /* Rot(k, q) = cos q (E - k k^T) + sin q [k] + k k^T */
    const double *k = out->axis;
    double P[9], K[9], Q[9];
    sp_skew(k, K);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            Q[3 * r + c] = k[r] * k[c];
            P[3 * r + c] = (r == c ? 1.0 : 0.0) - Q[3 * r + c];
        }
    sp_matmul(j->origin_R, P, out->Ra);
    sp_matmul(j->origin_R, K, out->Rb);
    sp_matmul(j->origin_R, Q, out->Rc);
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
    set_rigid(&model->body[0], &p->base);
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
        const st_joint_params *j = &p->joint[k];
        const int src = j->mimic_source == -1 ? k : j->mimic_source;
        set_joint(&model->joint[k], j, coord_of[src]);
        set_rigid(&model->body[k + 1], &j->child);
        total += j->child.mass;
        if (j->mimic_source != -1 && p->joint[src].mode == ST_TORQUE)
            model->crba_only = 1;
    }
    model->total_mass = total;
    memcpy(model->frame, p->frame, sizeof(st_frame_params) * (size_t)p->n_frames);
    return 0;
}

SATTREE_API int st_model_n_q(const st_model *model) { return model->n_q; }
SATTREE_API double st_model_total_mass(const st_model *model) { return model->total_mass; }
