/*
 * guard.h: the FMI state machine of the generic layer in one table: the
 * modes each FMI function may be called in (FMI 2.0.4 §3.2.3 / §4.2.4 and
 * FMI 3.0 §3.2, the state-machine figures), and the guard that checks them.
 *
 * The table is shared by the FMI 2 and FMI 3 front ends (fmi2Functions.c,
 * fmi3Functions.c) and the generic code they call (instance.c,
 * cosimulation.c): one mask MASK_<name> per kind of call, where <name> is
 * the function's name without its fmi2/fmi3 prefix (fmi2Terminate and
 * fmi3Terminate: MASK_Terminate); calls that share their rule share a mask
 * (the five FMU-state functions: MASK_FMUState; every get or set of values:
 * MASK_GetValues, MASK_SetValues). A call outside its mask is an error,
 * logged as "<function> must not be called in state <state>." with the
 * function's own name (__func__).
 *
 * The pattern (a mask per function, checked by a macro that pastes its
 * name) is the one of the Modelica Association's Reference-FMUs.
 */
#ifndef FMI_GUARD_H
#define FMI_GUARD_H

#include "model.h"

/* set-up and shut-down */
#define MASK_SetDebugLogging ANY_STATE
#define MASK_SetupExperiment Instantiated /* FMI 2 */
#define MASK_EnterInitializationMode Instantiated
#define MASK_ExitInitializationMode InitializationMode
#define MASK_Terminate (EventMode | ContinuousTimeMode | StepMode)
#define MASK_Reset ANY_STATE

/* values (getFloat64s ... setInt32s of instance.c) */
#define MASK_GetValues (InitializationMode | EventMode | ContinuousTimeMode | StepMode | Terminated)
#define MASK_SetValues (Instantiated | InitializationMode | EventMode | ContinuousTimeMode | StepMode)

/* FMU state: get, set, size, serialize, deserialize */
#define MASK_FMUState (ANY_STATE & ~(unsigned int)ConfigurationMode)

/* Model Exchange */
#define MASK_EnterEventMode (EventMode | ContinuousTimeMode)
#define MASK_UpdateDiscreteStates EventMode /* FMI 2: fmi2NewDiscreteStates */
#define MASK_EnterContinuousTimeMode EventMode
#define MASK_CompletedIntegratorStep ContinuousTimeMode
#define MASK_SetTime (EventMode | ContinuousTimeMode)
#define MASK_SetContinuousStates ContinuousTimeMode
#define MASK_GetContinuousStates (InitializationMode | EventMode | ContinuousTimeMode | Terminated)
#define MASK_GetDerivatives MASK_GetContinuousStates
#define MASK_GetNominalsOfContinuousStates (Instantiated | MASK_GetContinuousStates)
#define MASK_GetEventIndicators (InitializationMode | EventMode | ContinuousTimeMode | Terminated)
#define MASK_GetNumberOf ANY_STATE /* FMI 3: fmi3GetNumberOfEventIndicators, ...OfContinuousStates */
#define MASK_EvaluateDiscreteStates (EventMode | ContinuousTimeMode | StepMode) /* FMI 3 */

/* Co-Simulation */
#define MASK_DoStep StepMode
#define MASK_GetStatus (StepMode | Terminated) /* FMI 2: fmi2Get*Status */

/* The guard an FMI function starts with: a null instance returns `error`; the call is logged (debug);
 * a call in a state outside MASK_<name> is logged as an error with the function's name and returns
 * `error`. comp: the instance as a ModelInstance pointer. */
#define FMI_GUARD(comp, name, error)                                                               \
    do {                                                                                            \
        if (!(comp)) return (error);                                                                \
        logDebug((comp), "%s", __func__);                                                           \
        if (checkState((comp), __func__, MASK_##name) > Warning) return (error);                    \
    } while (0)

#endif
