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
} ModelData;

/* Scratch memory of the core, never part of the FMU state. */
typedef struct {
    sat_data data;
} ModelWorkspace;

#endif
