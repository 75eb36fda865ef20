/*
 * config.h of the tree controller FMU: what the generic FMI layer (fmu_src/fmi/model.h) needs to
 * know about this model. A sampled controller: no continuous states, its own Co-Simulation step,
 * one Int32 parameter (method), no Model Exchange interface.
 *
 * variables.h is generated (fmu_src/tree_controller_fmu/generate.py) for one robot, its actuators
 * and its joint trajectory: the variable table, the start values, the constants ROBOT_PARAMS,
 * ACTUATORS and TRAJECTORY, and the mappings of the values onto tc_settings and of tc_outputs
 * onto the outputs.
 */
#ifndef TREE_CONTROLLER_CONFIG_H
#define TREE_CONTROLLER_CONFIG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "treectl.h"

#define NX 0
#define MODEL_BOOLEAN 0
#define MODEL_INT32 1
#define MODEL_DISCRETE_STEP 1
#define MODEL_EXCHANGE 0
#define MODEL_CHECK_STATE 1

#include "variables.h"

/* Everything that makes up the FMU state; plain and pointer-free (a memcpy copies it). */
typedef struct {
    double real[N_VARIABLES];   /* every Float64 variable by value reference */
    int32_t int32[N_VARIABLES]; /* every Int32 variable by value reference */
    bool model_ready;           /* `model` is made from the current parameter values */
    double start_time;          /* the run's start: the control samples are start_time + k sample.period */
    double next_sample;         /* when the law is sampled next (a step starting earlier holds the outputs) */
    tc_model model;             /* the controller's constant model (tc_init) */
} ModelData;

/* Scratch memory, never part of the FMU state. */
typedef struct {
    tc_data data;
} ModelWorkspace;

#endif
