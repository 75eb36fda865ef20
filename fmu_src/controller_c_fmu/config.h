/*
 * config.h of the native BaseControllerC FMU: what the generic FMI layer
 * (fmu_src/fmi/model.h) needs to know about this model.
 *
 * A sampled controller: no continuous states, its own Co-Simulation step,
 * Int32 parameters (method, wheel.failed, sensor.delay, sensor.seed, arm.*, ...), no
 * Model Exchange interface, and the plan (the joint angles of both arms at
 * every control period) on the heap of the workspace.
 *
 * variables.h is generated (fmu_src/controller_c_fmu/generate.py) from the
 * controller's variable table and the parameter set: MODEL_IDENTIFIER,
 * INSTANTIATION_TOKEN, N_VARIABLES, VR_INPUTS, MODEL_VARIABLES, the start
 * values, the mapping of parameters onto satctl_settings and of
 * satctl_outputs onto the outputs, and the robot constant ROBOT.
 */
#ifndef CONTROLLER_CONFIG_H
#define CONTROLLER_CONFIG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "satctl.h"

#define NX 0
#define MODEL_BOOLEAN 0
#define MODEL_INT32 1
#define MODEL_DISCRETE_STEP 1
#define MODEL_EXCHANGE 0
#define MODEL_WORKSPACE_MEMORY 1
#define MODEL_CHECK_STATE 1

#include "variables.h"

/* Everything that makes up the FMU state; plain and pointer-free (a memcpy copies it). */
typedef struct {
    double real[N_VARIABLES];   /* every Float64 variable by value reference: parameters, inputs, held outputs */
    int32_t int32[N_VARIABLES]; /* every Int32 variable by value reference */
    bool model_ready;           /* `settings`, `model` and `sensor` are made from the current parameter values */
    satctl_settings settings;   /* from the parameter values (settings_from_values) */
    satctl_model model;         /* the controller's constant model (satctl_init) */
    satctl_sensor sensor;       /* noise stream and delay line of the measurement, acceleration estimate */
    bool tracking_warned;       /* the run has logged a step whose compensated joints fell back to the plan */
} ModelData;

/* Scratch memory and the plan, never part of the FMU state. */
typedef struct {
    satctl_data data;
    double *plan;                  /* plan_rows x SAT_NQ joint angles (comp->allocate), NULL: none */
    size_t plan_rows;
    satctl_settings plan_settings; /* the settings the plan was made from */
} ModelWorkspace;

#endif
