/*
 * config.h of the plant FMUs: what the generic FMI layer (fmu_src/fmi/model.h)
 * needs to know about the model. One model.c serves the CombinedSystem plant and
 * the plant of any tree robot, both on the general tree core (sattree.h); the
 * generated variables.h says where the robot comes from.
 *
 * variables.h is generated (fmu_src/plant_fmu/generate.py) from the plant's
 * variable table and start values: MODEL_IDENTIFIER, INSTANTIATION_TOKEN,
 * N_VARIABLES, NX, the VR_* / N_* defines, MODEL_VARIABLES, start values, the
 * state vector, the joint coordinates' variables (COORD_*), and the core's part:
 * the parameter mapping onto the reference's sat_params, turned into the tree at
 * run time by st_params_from_reference (CombinedSystem, sattree_reference.h), or
 * the robot compiled in as st_params with PLANT_CORE_SATTREE defined (a tree plant).
 */
#ifndef PLANT_CONFIG_H
#define PLANT_CONFIG_H

#include <stdbool.h>
#include <stdint.h>

#include "variables.h"

typedef st_model CoreModel;
typedef st_data CoreData;
typedef st_base CoreBase;

/* the length of an array of n elements, n possibly 0 (a robot without thrusters or wheels) */
#define AT_LEAST_ONE(n) ((n) > 0 ? (n) : 1)

/* wheel.ok[k] changes at wheel.fail_time[k]: substeps are split there, Model Exchange gets time events */
#define MODEL_TIME_EVENTS 1
/* solver.method is an Int32 parameter */
#define MODEL_INT32 1

/* the smallest solver.rtol accepted: below it the error test would chase the states' round-off */
#define SOLVER_RTOL_MIN 1e-14

/* One evaluation of the plant at a time and state (model.c, evaluate_plant). */
typedef struct {
    CoreBase base;
    double q[N_COORDS_ALLOC], qd[N_COORDS_ALLOC]; /* the joint coordinates */
    double u[N_COORDS_ALLOC];   /* their inputs: acceleration (prescribed) or generalized force (torque) */
    double qdd[N_COORDS_ALLOC]; /* every coordinate's acceleration */
    double h_wheels[3];    /* base frame */
    double control[6];     /* actuator wrench, inertial, about the base frame origin (the reference's base CoM) */
    double disturbance[6]; /* inertial */
    double acc[6];
    double reaction[6];    /* the core's reaction wrench of this evaluation (st_data_reaction) */
} Evaluation;

/* Everything that makes up the FMU state; plain and pointer-free (a memcpy copies it). */
typedef struct {
    double real[N_VARIABLES];    /* every Float64 variable, indexed by value reference (wheel.ok included) */
    bool boolean[N_VARIABLES];   /* every Boolean variable, indexed by value reference */
    int32_t int32[N_VARIABLES];  /* every Int32 variable, indexed by value reference */
    double joint_time;           /* time at which the joint inputs q, qd hold (origin of the extrapolation) */
    bool model_ready;            /* `model` is built from the current parameter values */
    CoreModel model;             /* the dynamics core's constant model */
    double thruster_u[AT_LEAST_ONE(N_THRUSTER_FMAX)][3]; /* unit force directions, base frame */
    double wheel_axis[AT_LEAST_ONE(N_WHEEL_J)][3];       /* unit spin axes, base frame */
    /* The last successful evaluation, with the time and the states it was made at (model.c, evaluation):
     * every set of a variable, a change of wheel.ok, entering initialization and the start values clear
     * eval_valid; time and states are compared bit for bit. Part of the state, so that a restored FMU
     * state brings the evaluation of its own values. */
    bool eval_valid;
    double eval_time;
    double eval_x[NX];
    Evaluation eval;
} ModelData;

/* Scratch memory of the core, never part of the FMU state. */
typedef struct {
    CoreData data;
} ModelWorkspace;

#endif
