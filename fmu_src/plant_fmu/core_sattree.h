/*
 * core_sattree.h: model.c's calls into the general tree core (sattree.h), for the
 * plant of any tree robot (fmu_src/plant_fmu/tree.py). The robot is constant data
 * of the generated variables.h (ROBOT_PARAMS), its named frames' outputs the table
 * FRAME_OUTPUTS. Included by model.c after its rotation helpers; the same
 * definitions as core_reference.h (which see): the poses are the named frames'. A
 * tree plant's torque joints have limits (N_TORQUE_LIMITS > 0; the CombinedSystem
 * plant has none): TORQUE_LIMITS, per limited coordinate its index and the value
 * references of <joint>.tau_max and <joint>.tau_applied (model.c clamps).
 */
#ifndef PLANT_CORE_SATTREE_H
#define PLANT_CORE_SATTREE_H

static int core_init(CoreModel *model, const double real[N_VARIABLES], char *msg, size_t n) {
    char raw[512];
    (void)real; /* the robot is no parameter */
    if (st_model_init(model, &ROBOT_PARAMS, raw, sizeof(raw)) != 0) {
        snprintf(msg, n, "the robot compiled into this FMU: %s", raw);
        return 1;
    }
    return 0;
}

#define N_POSES N_FRAME_OUTPUTS

#if N_TORQUE_LIMITS > 0 /* a robot may have no torque joint */
static const int TORQUE_LIMITS[N_TORQUE_LIMITS][3] = TORQUE_LIMITS_INIT;
#endif

#if N_POSES > 0 /* a robot may have no named frame */
static int core_pose_frame(int f) { return FRAME_OUTPUTS[f][0]; }

static void core_pose_output(int f, const double p[3], const double R[9], double real[N_VARIABLES]) {
    for (int j = 0; j < 3; j++) real[FRAME_OUTPUTS[f][1] + j] = p[j];
    matrix_to_euler_xyz(R, &real[FRAME_OUTPUTS[f][2]]);
}
#endif

#endif
