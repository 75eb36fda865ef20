/*
 * config.h of the CombinedSystem plant FMU: what the generic FMI layer
 * (fmu_src/fmi/model.h) needs to know about this model.
 *
 * variables.h is generated (fmu_src/plant_fmu/generate.py) from the variable
 * table and the parameter set: MODEL_IDENTIFIER, INSTANTIATION_TOKEN,
 * N_VARIABLES, NX, the VR_* / N_* defines, MODEL_VARIABLES, start values,
 * the state vector and the parameter mapping onto the core's sat_params.
 */
#ifndef PLANT_CONFIG_H
#define PLANT_CONFIG_H

#include <stdbool.h>
#include <stdint.h>

#include "satdyn.h"
#include "variables.h"

/* wheel.ok[k] changes at wheel.fail_time[k]: substeps are split there, Model Exchange gets time events */
#define MODEL_TIME_EVENTS 1
/* solver.method is an Int32 parameter */
#define MODEL_INT32 1

/* the smallest solver.rtol accepted: below it the error test would chase the states' round-off */
#define SOLVER_RTOL_MIN 1e-14

/* One evaluation of the plant at a time and state (model.c, evaluate_plant). */
typedef struct {
    sat_base base;
    double q[SAT_NQ], qd[SAT_NQ], qdd[SAT_NQ];
    double h_wheels[3];    /* base frame */
    double control[6];     /* actuator wrench, inertial, about the base CoM */
    double disturbance[6]; /* inertial */
    double acc[6];
    double reaction[6];    /* the core's reaction wrench of this evaluation (sat_data_reaction) */
} Evaluation;

/* Everything that makes up the FMU state; plain and pointer-free (a memcpy copies it). */
typedef struct {
    double real[N_VARIABLES];    /* every Float64 variable, indexed by value reference (wheel.ok included) */
    bool boolean[N_VARIABLES];   /* every Boolean variable, indexed by value reference */
    int32_t int32[N_VARIABLES];  /* every Int32 variable, indexed by value reference */
    double joint_time;           /* time at which the joint inputs q, qd hold (origin of the extrapolation) */
    bool model_ready;            /* `model` is built from the current parameter values */
    sat_model model;             /* the dynamics core's constant model */
    double thruster_u[N_THRUSTER_FMAX][3]; /* unit force directions, base frame */
    double wheel_axis[N_WHEEL_J][3];       /* unit spin axes, base frame */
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
    sat_data data;
} ModelWorkspace;

#endif
