/*
 * core_reference.h: what the CombinedSystem plant adds to model.c: the reference robot
 * (satdyn.h's sat_params, its model parameters) on the general tree core (sattree.h),
 * through st_params_from_reference (sattree_reference.h). Included by model.c after
 * its rotation helpers; the tree plant's counterpart is core_sattree.h, with the same
 * definitions:
 *   core_init         builds the core's model from the parameter values (0 on
 *                     success; else a message naming the variable);
 *   N_POSES           the frames whose poses are outputs: here the target's (the
 *                     "target" frame), its centroid and Z-Y-X Euler angles;
 *   core_pose_frame   the core's index of pose f;
 *   core_pose_output  writes pose f (origin p, rotation R) into its variables.
 * model.c's core_dynamics and core_outputs (momentum, centre of mass, the poses) are sattree's for both.
 */
#ifndef PLANT_CORE_REFERENCE_H
#define PLANT_CORE_REFERENCE_H

/* Z-Y-X Euler angles (psi, theta, phi) of R = Rz(psi) Ry(theta) Rx(phi). */
static void matrix_to_euler_zyx(const double R[9], double e[3]) {
    e[1] = -asin(clamp_unit(R[6]));
    e[2] = atan2(R[7], R[8]);
    e[0] = atan2(R[3], R[0]);
}

/* The core names fields as sat_params does (e.g. "arm_a_link[3].mass"); say the variable's name. */
static void core_message_to_variables(const char *msg, char *out, size_t n) {
    int best = -1;
    size_t best_len = 0;
    for (int i = 0; i < N_CORE_FIELD_NAMES; i++) {
        const size_t len = strlen(CORE_FIELD_NAMES[i][0]);
        if (len <= best_len || strncmp(msg, CORE_FIELD_NAMES[i][0], len) != 0) continue;
        const char next = msg[len];
        if (next == '\0' || next == ' ' || next == ':' || next == '=') {
            best = i;
            best_len = len;
        }
    }
    if (best >= 0)
        snprintf(out, n, "%s%s", CORE_FIELD_NAMES[best][1], msg + best_len);
    else
        snprintf(out, n, "%s", msg);
}

static int core_init(CoreModel *model, const double real[N_VARIABLES], char *msg, size_t n) {
    sat_params params;
    st_params tree; /* the reference robot as a tree (about 20 kB, on the stack of this rare call) */
    char raw[512];
    core_params_from_values(&params, real);
    if (st_params_from_reference(&params, &tree, raw, sizeof(raw)) != 0) {
        core_message_to_variables(raw, msg, n); /* sat_model_init's checks name the sat_params field */
        return 1;
    }
    if (st_model_init(model, &tree, raw, sizeof(raw)) != 0) {
        snprintf(msg, n, "the reference robot as a tree: %s", raw);
        return 1;
    }
    return 0;
}

#define N_POSES 1

static int core_pose_frame(int f) {
    (void)f;
    return ST_REF_N_JOINTS + 1 + ST_REF_TARGET;
}

static void core_pose_output(int f, const double p[3], const double R[9], double real[N_VARIABLES]) {
    (void)f;
    for (int j = 0; j < 3; j++) real[VR_TARGET_R + j] = p[j];
    matrix_to_euler_zyx(R, &real[VR_TARGET_EULER]);
}

#endif
