/*
 * satdyn_model.c: the constant model of the dynamics core, built once from
 * the raw parameters (sat_params) and checked on the way (satdyn.h
 * sat_model_init). The dynamics that use it are satdyn.c's.
 *
 * What it does: every number finite, masses > 0, inertias symmetric, positive
 * definite and obeying the triangle inequality of principal moments (the
 * checks of plant/parameters.py); then each body as the recursion needs it
 * (first moment, inertia about its frame origin), each D-H row with the trig
 * of its constant twist, the mount rotations, and the two lumped bodies: Arm-a's
 * link 7 with the target and Arm-b's last link with the camera (paper Eq. 18-19).
 *
 * Pure C11 + libm. No allocation, no global or static mutable state.
 */
#include "satdyn.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core_check.h"
#include "core_msg.h"
#include "spatial.h"

static int check_body(core_msgbuf *mb, const char *name, const sat_body *b, int check_com)
{
    return core_check_body(mb, name, b->mass, check_com ? b->com : NULL, b->inertia);
}

static int check_dh(core_msgbuf *mb, const char *name, const sat_dh *r)
{
    char field[96];
    const double *v[4] = {&r->a, &r->alpha, &r->d, &r->theta_offset};
    const char *n[4] = {"a", "alpha", "d", "theta_offset"};
    for (int i = 0; i < 4; ++i) {
        snprintf(field, sizeof field, "%s.%s", name, n[i]);
        if (core_check_finite(mb, field, v[i], 1))
            return 1;
    }
    return 0;
}

static int sat_validate(core_msgbuf *mb, const sat_params *p)
{
    char name[64];
    if (check_body(mb, "base", &p->base, 0))
        return 1;
    if (core_check_finite(mb, "arm_a_mount_position", p->arm_a_mount_position, 3) ||
        core_check_finite(mb, "arm_a_mount_euler_xyz", p->arm_a_mount_euler_xyz, 3))
        return 1;
    for (int i = 0; i < SAT_NA; ++i) {
        snprintf(name, sizeof name, "arm_a_dh[%d]", i);
        if (check_dh(mb, name, &p->arm_a_dh[i]))
            return 1;
        snprintf(name, sizeof name, "arm_a_link[%d]", i);
        if (check_body(mb, name, &p->arm_a_link[i], 1))
            return 1;
    }
    if (core_check_finite(mb, "arm_b_mount_position", p->arm_b_mount_position, 3) ||
        core_check_finite(mb, "arm_b_mount_euler_xyz", p->arm_b_mount_euler_xyz, 3) ||
        check_dh(mb, "arm_b_pitch_row", &p->arm_b_pitch_row) ||
        check_dh(mb, "arm_b_yaw_row", &p->arm_b_yaw_row) ||
        check_body(mb, "arm_b_cross", &p->arm_b_cross, 1) ||
        check_body(mb, "arm_b_link", &p->arm_b_link, 1) ||
        check_body(mb, "arm_b_camera", &p->arm_b_camera, 1) ||
        core_check_finite(mb, "monitoring_point", p->monitoring_point, 3) ||
        check_body(mb, "target", &p->target, 0) ||
        core_check_finite(mb, "target_centroid_in_frame7", p->target_centroid_in_frame7, 3) ||
        core_check_finite(mb, "target_euler_xyz_in_frame7", p->target_euler_xyz_in_frame7, 3))
        return 1;
    return 0;
}

static void sat_set_rigid(sat_rigid *out, double mass, const double com[3], const double inertia[9])
{
    out->mass = mass;
    for (int i = 0; i < 3; ++i) {
        out->com[i] = com[i];
        out->mcom[i] = mass * com[i];
    }
    for (int i = 0; i < 3; ++i)       /* exactly symmetric */
        for (int j = 0; j < 3; ++j)
            out->inertia[3 * i + j] = 0.5 * (inertia[3 * i + j] + inertia[3 * j + i]);
    memcpy(out->inertia_origin, out->inertia, sizeof out->inertia);
    sp_parallel_axis(out->inertia_origin, mass, com);
}

/* Lump body 2 (frame at p12, rotation R12 in body 1's frame) into body 1: paper Eq. 18-19. */
static void merge(sat_rigid *out, const sat_body *b1, const sat_body *b2, const double R12[9], const double p12[3])
{
    const double m = b1->mass + b2->mass;
    double c2[3], c[3], d1[3], d2[3], I[9];
    sp_matvec(R12, b2->com, c2);
    for (int i = 0; i < 3; ++i) {
        c2[i] += p12[i];
        c[i] = (b1->mass * b1->com[i] + b2->mass * c2[i]) / m;      /* Eq. 18 */
        d1[i] = b1->com[i] - c[i];
        d2[i] = c2[i] - c[i];
    }
    sp_congruence(R12, b2->inertia, I);
    for (int i = 0; i < 9; ++i)
        I[i] += b1->inertia[i];
    sp_parallel_axis(I, b1->mass, d1);                                     /* Eq. 19 */
    sp_parallel_axis(I, b2->mass, d2);
    sat_set_rigid(out, m, c, I);
}

static void set_row(sat_row *out, const sat_dh *dh)
{
    out->a = dh->a;
    out->d = dh->d;
    out->cos_alpha = cos(dh->alpha);
    out->sin_alpha = sin(dh->alpha);
    out->theta_offset = dh->theta_offset;
}

SATDYN_API size_t sat_model_size(void) { return sizeof(sat_model); }
SATDYN_API size_t sat_data_size(void) { return sizeof(sat_data); }
SATDYN_API size_t sat_params_size(void) { return sizeof(sat_params); }

SATDYN_API int sat_model_init(sat_model *model, const sat_params *p, char *msg, size_t msg_len)
{
    core_msgbuf mb = {msg, msg_len};
    if (msg != NULL && msg_len > 0)
        msg[0] = '\0';
    if (model == NULL || p == NULL)
        return core_fail(&mb, "sat_model_init: model and params must not be NULL");
    if (sat_validate(&mb, p))
        return 1;

    memset(model, 0, sizeof *model);
    const double zero[3] = {0.0, 0.0, 0.0};
    const double eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};

    sat_set_rigid(&model->base, p->base.mass, zero, p->base.inertia);

    sp_euler_xyz(p->arm_a_mount_euler_xyz, model->arm_a_mount_R);
    memcpy(model->arm_a_mount_p, p->arm_a_mount_position, sizeof model->arm_a_mount_p);
    sp_euler_xyz(p->target_euler_xyz_in_frame7, model->target_R7);
    memcpy(model->target_p7, p->target_centroid_in_frame7, sizeof model->target_p7);
    for (int i = 0; i < SAT_NA; ++i) {
        set_row(&model->arm_a_row[i], &p->arm_a_dh[i]);
        if (i < SAT_NA - 1) {
            sat_set_rigid(&model->arm_a_body[i], p->arm_a_link[i].mass, p->arm_a_link[i].com, p->arm_a_link[i].inertia);
        } else {
            sat_body target = p->target;
            memset(target.com, 0, sizeof target.com);   /* the target frame is at its centroid */
            merge(&model->arm_a_body[i], &p->arm_a_link[i], &target, model->target_R7, model->target_p7);
        }
    }

    sp_euler_xyz(p->arm_b_mount_euler_xyz, model->arm_b_mount_R);
    memcpy(model->arm_b_mount_p, p->arm_b_mount_position, sizeof model->arm_b_mount_p);
    set_row(&model->arm_b_pitch, &p->arm_b_pitch_row);
    set_row(&model->arm_b_yaw, &p->arm_b_yaw_row);
    sat_set_rigid(&model->arm_b_cross, p->arm_b_cross.mass, p->arm_b_cross.com, p->arm_b_cross.inertia);
    sat_set_rigid(&model->arm_b_link, p->arm_b_link.mass, p->arm_b_link.com, p->arm_b_link.inertia);
    merge(&model->arm_b_last, &p->arm_b_link, &p->arm_b_camera, eye, zero);
    memcpy(model->monitoring_point, p->monitoring_point, sizeof model->monitoring_point);

    double total = model->base.mass;
    for (int i = 0; i < SAT_NA; ++i)
        total += model->arm_a_body[i].mass;
    total += SAT_NB_SEG * SAT_NB_UJ * (model->arm_b_cross.mass + model->arm_b_link.mass)
           - model->arm_b_link.mass + model->arm_b_last.mass;
    model->total_mass = total;
    return 0;
}

SATDYN_API double sat_model_total_mass(const sat_model *model) { return model->total_mass; }
