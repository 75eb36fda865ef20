/*
 * core_sattree.h: model.c's calls into the general tree core (sattree.h), for the
 * plant of any tree robot (fmu_src/plant_fmu/tree.py). The robot is constant data
 * of the generated variables.h (ROBOT_PARAMS), its named frames' outputs the table
 * FRAME_OUTPUTS. Included by model.c after its rotation helpers; the same two
 * functions as core_satdyn.h (which see).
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

static void core_frame_outputs(const CoreModel *model, CoreData *data, const Evaluation *e, double real[N_VARIABLES]) {
    for (int f = 0; f < N_FRAME_OUTPUTS; f++) {
        double R[9];
        st_frame_pose(model, data, &e->base, e->q, FRAME_OUTPUTS[f][0], &real[FRAME_OUTPUTS[f][1]], R);
        matrix_to_euler_xyz(R, &real[FRAME_OUTPUTS[f][2]]);
    }
}

#endif
