/*
 * core_satdyn.h: model.c's calls into the reference robot's dynamics core
 * (satdyn.h), for the CombinedSystem plant. Included by model.c after its rotation
 * helpers; the tree plant's counterpart is core_sattree.h, with the same three
 * functions:
 *   core_init      builds the core's model from the parameter values (0 on success;
 *                  else a message naming the variable);
 *   core_dynamics  the base acceleration, every coordinate's acceleration and the
 *                  reaction wrench of one evaluation (all joints prescribed here);
 *   core_outputs   the outputs only the core computes: the target's pose, the
 *                  momentum and the system's centre of mass.
 */
#ifndef PLANT_CORE_SATDYN_H
#define PLANT_CORE_SATDYN_H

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
    char raw[512];
    core_params_from_values(&params, real);
    if (sat_model_init(model, &params, raw, sizeof(raw)) != 0) {
        core_message_to_variables(raw, msg, n);
        return 1;
    }
    return 0;
}

static void core_dynamics(const CoreModel *model, CoreData *data, Evaluation *e, const double wrench[6]) {
    sat_forward_dynamics(model, data, &e->base, e->q, e->qd, e->u, wrench, e->h_wheels, e->acc);
    memcpy(e->qdd, e->u, sizeof(e->qdd)); /* every joint is prescribed: u is its acceleration */
    memcpy(e->reaction, sat_data_reaction(data), sizeof(e->reaction));
}

static void core_outputs(const CoreModel *model, CoreData *data, const Evaluation *e, double real[N_VARIABLES]) {
    /* target pose, momentum and system CoM in one kinematics pass (bit for bit the three separate calls) */
    double p[3], Rt[9];
    sat_outputs(model, data, &e->base, e->q, e->qd, e->h_wheels, p, Rt, &real[VR_MOMENTUM_P], &real[VR_MOMENTUM_L],
                &real[VR_SYSTEM_COM]);
    for (int j = 0; j < 3; j++) real[VR_TARGET_R + j] = p[j];
    matrix_to_euler_zyx(Rt, &real[VR_TARGET_EULER]);
}

#endif
