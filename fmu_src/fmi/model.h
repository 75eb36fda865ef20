/*
 * model.h: the interface between the generic FMI layer and one model.
 *
 * The generic layer (instance.c, cosimulation.c, fmi2Functions.c,
 * fmi3Functions.c, guard.h) implements everything FMI: the state machine
 * (guard.h: the modes each FMI function may be called in, one table), argument
 * and value checks, logging, FMU state, the fixed-step Co-Simulation
 * integrator. It knows nothing about the model beyond this header.
 *
 * A model provides a folder with
 *   config.h  - MODEL_IDENTIFIER, INSTANTIATION_TOKEN, the number of
 *               continuous states NX, the variable table (N_VARIABLES,
 *               MODEL_VARIABLES[], generated from the model's variable table)
 *               and two structs: ModelData (everything that makes up the FMU
 *               state; pointer-free) and ModelWorkspace (scratch memory and
 *               what the model allocates, never part of the state);
 *   model.c   - the callbacks declared at the end of this file; it calls no
 *               FMI function. A model whose values are real[] and int32[] of
 *               ModelData and whose model is built from its parameters
 *               includes model_values.h for the value callbacks.
 *
 * Value references index MODEL_VARIABLES directly (vr 0 is the independent
 * variable "time"), so one table serves FMI 2 and FMI 3 alike.
 *
 * Optional features, switched on in config.h (each 0 when not defined, except
 * MODEL_BOOLEAN and MODEL_EXCHANGE); what a model must then implement is said
 * at its callbacks:
 *   MODEL_BOOLEAN          1 (default): the model has Boolean variables;
 *   MODEL_INT32            the model has Int32 variables (FMI 2 Integer, FMI 3 Int32);
 *   MODEL_DISCRETE_STEP    a Co-Simulation step is the model's own (modelDoStep)
 *                          instead of the RK4 integration of its continuous states;
 *   MODEL_EXCHANGE         1 (default): the FMU offers Model Exchange; 0: Co-Simulation
 *                          only, the Model Exchange functions are refused;
 *   MODEL_WORKSPACE_MEMORY the model allocates memory in its ModelWorkspace (with
 *                          comp->allocate) and releases it in modelReleaseWorkspace;
 *   MODEL_CHECK_STATE      a deserialized FMU state is checked by modelCheckState
 *                          before it can be set;
 *   MODEL_TIME_EVENTS      the model's discrete variables change at times it knows in
 *                          advance (modelNextEventTime, modelUpdateDiscreteStates): a
 *                          Co-Simulation step that would pass such a time ends there,
 *                          and Model Exchange reports it as the next time event.
 * Without continuous states (NX == 0) a model does its own step and has no Model
 * Exchange interface.
 *
 * Co-Simulation integrates the continuous states with the method the model's
 * modelSolverSettings names: fixed-step classic RK4 (substeps of h) or an
 * embedded Runge-Kutta pair with error control (Bogacki-Shampine 3(2),
 * RK4(3), Dormand-Prince 5(4); rtol, atol). Steps never cross a communication point
 * (the inputs jump there); the adaptive step size the controller proposes
 * carries over to the next communication step and is part of the FMU state.
 */
#ifndef FMI_MODEL_H
#define FMI_MODEL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef uint32_t ValueReference;

typedef enum { OK, Warning, Discard, Error, Fatal } Status;

typedef enum { ModelExchange, CoSimulation } InterfaceType;

/* Modes of the FMI state machines (FMI 3 names; FMI 2's StepComplete is StepMode). */
typedef enum {
    StartAndEnd = 1 << 0,
    ConfigurationMode = 1 << 1,
    Instantiated = 1 << 2,
    InitializationMode = 1 << 3,
    EventMode = 1 << 4,
    ContinuousTimeMode = 1 << 5,
    StepMode = 1 << 6,
    Terminated = 1 << 7
} ModelState;

#define ANY_STATE                                                                                   \
    (Instantiated | InitializationMode | EventMode | ContinuousTimeMode | StepMode | Terminated |  \
     ConfigurationMode)

/* One row of the variable table. */
typedef enum { TypeFloat64, TypeBoolean, TypeInt32 } VariableType;
typedef enum {
    CausalityParameter,
    CausalityCalculatedParameter,
    CausalityInput,
    CausalityOutput,
    CausalityLocal,
    CausalityIndependent
} Causality;
typedef enum {
    VariabilityConstant,
    VariabilityFixed,
    VariabilityTunable,
    VariabilityDiscrete,
    VariabilityContinuous
} Variability;
typedef enum { InitialNone, InitialExact, InitialApprox, InitialCalculated } Initial;

typedef struct {
    const char *name;
    uint8_t type;        /* VariableType */
    uint8_t causality;   /* Causality */
    uint8_t variability; /* Variability */
    uint8_t initial;     /* Initial */
} VariableInfo;

#include "config.h"

#ifndef MODEL_BOOLEAN
#define MODEL_BOOLEAN 1
#endif
#ifndef MODEL_INT32
#define MODEL_INT32 0
#endif
#ifndef MODEL_DISCRETE_STEP
#define MODEL_DISCRETE_STEP 0
#endif
#ifndef MODEL_EXCHANGE
#define MODEL_EXCHANGE 1
#endif
#ifndef MODEL_WORKSPACE_MEMORY
#define MODEL_WORKSPACE_MEMORY 0
#endif
#ifndef MODEL_CHECK_STATE
#define MODEL_CHECK_STATE 0
#endif
#ifndef MODEL_TIME_EVENTS
#define MODEL_TIME_EVENTS 0
#endif
#if NX == 0 && (MODEL_EXCHANGE || !MODEL_DISCRETE_STEP)
#error "a model without continuous states (NX 0) needs MODEL_DISCRETE_STEP 1 and MODEL_EXCHANGE 0"
#endif

/* Co-Simulation integration methods (modelSolverSettings). */
typedef enum {
    SolverRK4 = 0,  /* classic fourth-order Runge-Kutta, fixed substeps of h */
    SolverBS32 = 1, /* Bogacki-Shampine 3(2), error-controlled */
    SolverRK43 = 2, /* classic RK4 with a third-order estimate from the derivative at the new point */
    SolverDP54 = 3  /* Dormand-Prince 5(4), error-controlled */
} SolverMethod;
#define N_SOLVER_METHODS 4

typedef struct {
    int method;  /* SolverMethod */
    double h;    /* RK4 substep (s) */
    double rtol; /* adaptive methods: relative tolerance of every state */
    double atol; /* adaptive methods: absolute tolerance, in units of each state's nominal */
} SolverSettings;

/* What the Co-Simulation integrator carries from one communication step to the next (FMU state). */
typedef struct {
    double h;           /* adaptive methods: the step size the controller proposes next (0: none yet) */
    double steps;       /* accepted steps (RK4: substeps or their pieces) since the start */
    double rejected;    /* rejected steps since the start */
    double evaluations; /* derivative evaluations of the integrator since the start */
} SolverState;

/* The part of an instance that is its FMU state: pointer-free, so that a
 * copy (memcpy) is a complete snapshot and serialization is that copy. */
typedef struct {
    double time;
    ModelState state;
    bool valuesValid; /* model's computed variables are up to date */
    SolverState solver;
    ModelData data;
} InstanceState;

typedef struct ModelInstance ModelInstance;

/* Forwards a finished message to the importer (set by the FMI 2 or FMI 3 front end). */
typedef void (*LogForward)(const ModelInstance *comp, Status status, const char *category,
                           const char *message);

struct ModelInstance {
    /* not part of the FMU state */
    char *instanceName;
    InterfaceType type;
    int fmiVersion;
    bool loggingOn;
    void *environment;     /* the importer's component or instance environment */
    void (*logger)(void);  /* the importer's log callback, cast back by the front end */
    LogForward forward;
    void *(*allocate)(size_t nobj, size_t size);
    void (*release)(void *p);
    ModelWorkspace work;

    /* the FMU state */
    InstanceState s;
};

/* ------------------------------------------------------------------ */
/* generic services (instance.c)                                       */
/* ------------------------------------------------------------------ */

/* Creates an instance (all memory through allocate), NULL if allocation fails. */
ModelInstance *createModelInstance(const char *instanceName, InterfaceType type, int fmiVersion,
                                   bool loggingOn, void *environment, void (*logger)(void),
                                   LogForward forward, void *(*allocate)(size_t, size_t),
                                   void (*release)(void *));
void freeModelInstance(ModelInstance *comp);
/* Back to the instantiated state with start values (fmi2Reset / fmi3Reset). */
void resetModelInstance(ModelInstance *comp);

/* Logging: errors and warnings always reach the importer, debug messages only if logging is on. */
void logError(const ModelInstance *comp, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void logWarning(const ModelInstance *comp, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void logDebug(const ModelInstance *comp, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* fmi2SetDebugLogging / fmi3SetDebugLogging: debug messages are on if loggingOn and either no
 * category or "logDebug" is given; an unknown category is an error (loggingOn left as it was). */
Status setDebugLogging(ModelInstance *comp, const char *function, bool loggingOn, size_t nCategories,
                       const char *const categories[]);

/* Mode check of an FMI function: OK if comp->s.state is in the mask, else logs and returns Error. */
Status checkState(const ModelInstance *comp, const char *function, unsigned int allowedStates);
const char *stateName(ModelState state);

/* Whole value-reference arrays, with every check (known vr, type, causality
 * and variability against the mode, finite numbers). A failed check logs a
 * message naming the variable and the value, leaves the rest untouched and
 * returns Error. */
Status getFloat64s(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                   double values[]);
Status setFloat64s(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                   const double values[]);
/* Boolean variables (MODEL_BOOLEAN only). */
Status getBooleans(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                   bool values[]);
Status setBooleans(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                   const bool values[]);
/* Int32 variables (MODEL_INT32 only). */
Status getInt32s(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                 int32_t values[]);
Status setInt32s(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                 const int32_t values[]);

/* An output (Float64) that is not a finite number: logs its name and value and returns Error (getFloat64s
 * refuses to hand one out; a model's own Co-Simulation step fails with it). */
Status checkOutputsFinite(const ModelInstance *comp, const char *function);

/* Shared mode transitions. */
Status enterInitialization(ModelInstance *comp, double startTime);
Status exitInitialization(ModelInstance *comp);

/* FMU state: a heap copy of comp->s; serialized form = a small header (with an FNV-1a 64 checksum of
 * the payload) + that copy; bytes whose checksum does not match are refused (with MODEL_CHECK_STATE,
 * deserialized data must also pass modelCheckState). */
Status getState(ModelInstance *comp, void **state);
Status setState(ModelInstance *comp, const void *state);
void freeState(ModelInstance *comp, void *state);
size_t serializedStateSize(void);
Status serializeState(ModelInstance *comp, const void *state, unsigned char *buffer, size_t size);
Status deserializeState(ModelInstance *comp, const unsigned char *buffer, size_t size, void **state);

/* Model Exchange helpers with the size checks (with MODEL_EXCHANGE 0 each logs and returns Error). */
Status getContinuousStatesChecked(ModelInstance *comp, const char *function, double x[], size_t nx);
Status setContinuousStatesChecked(ModelInstance *comp, const char *function, const double x[], size_t nx);
Status getDerivativesChecked(ModelInstance *comp, const char *function, double dx[], size_t nx);
Status getNominalsChecked(ModelInstance *comp, const char *function, double nominals[], size_t nx);
Status setTimeChecked(ModelInstance *comp, const char *function, double time);
/* Event mode of Model Exchange: the discrete variables at the current time (MODEL_TIME_EVENTS) and the
 * next time event (*defined false: none). */
void eventUpdate(ModelInstance *comp, bool *nextEventTimeDefined, double *nextEventTime);

/* Co-Simulation (cosimulation.c): checks the step against the instance's
 * time, then integrates [t, t + h] with the method of modelSolverSettings():
 * classic RK4 substeps of its h (the last substep is shorter when the
 * communication step is not a multiple of it) or an error-controlled embedded
 * pair that ends its last step on t + h; with MODEL_TIME_EVENTS a step ends
 * at an event time inside it. With MODEL_DISCRETE_STEP it calls modelDoStep
 * instead. The instance's time is t + h after a successful step. */
Status doStep(ModelInstance *comp, const char *function, double currentCommunicationPoint,
              double communicationStepSize);

/* ------------------------------------------------------------------ */
/* what the model implements (model.c)                                */
/* ------------------------------------------------------------------ */

/* Start values of every variable and of the model's private data. */
void modelSetStartValues(ModelInstance *comp);
/* Called when entering initialization mode with the start time. */
void modelEnterInitialization(ModelInstance *comp, double startTime);
/* Validates the parameters, builds what depends on them and the initial states. */
Status modelExitInitialization(ModelInstance *comp);
/* The model's computed variables (outputs, derivatives) at the current time, states and inputs. */
Status modelCalculateValues(ModelInstance *comp);

/* Value access by vr; the generic layer has already checked that the call is allowed. */
double modelGetFloat64(const ModelInstance *comp, ValueReference vr);
Status modelSetFloat64(ModelInstance *comp, ValueReference vr, double value);
/* MODEL_BOOLEAN only. */
bool modelGetBoolean(const ModelInstance *comp, ValueReference vr);
Status modelSetBoolean(ModelInstance *comp, ValueReference vr, bool value);
/* MODEL_INT32 only. */
int32_t modelGetInt32(const ModelInstance *comp, ValueReference vr);
Status modelSetInt32(ModelInstance *comp, ValueReference vr, int32_t value);

/* MODEL_DISCRETE_STEP only: the Co-Simulation step [t, t + h] (the generic layer has checked t
 * and h and sets the time to t + h when the step succeeds). */
Status modelDoStep(ModelInstance *comp, double t, double h);

/* MODEL_WORKSPACE_MEMORY only: releases (comp->release) what the model allocated in comp->work;
 * called when the instance is reset and before it is freed. */
void modelReleaseWorkspace(ModelInstance *comp);

/* MODEL_CHECK_STATE only: checks the model data of a deserialized FMU state (bytes of unknown
 * origin that carry this build's token) and may rebuild in it what derives from its variable
 * values; anything but OK or Warning refuses the bytes (log why). */
Status modelCheckState(const ModelInstance *comp, ModelData *data);

/* Continuous states (NX of them) and their derivatives: for Model Exchange and for the RK4
 * step (not needed with MODEL_DISCRETE_STEP and MODEL_EXCHANGE 0). */
void modelGetContinuousStates(const ModelInstance *comp, double x[]);
void modelSetContinuousStates(ModelInstance *comp, const double x[]);
Status modelGetDerivatives(ModelInstance *comp, double dx[]);
/* Value references of the states, in state-vector order (for the derivative structure). */
ValueReference modelStateValueReference(size_t i);
/* Nominal magnitude of each state (for an importer's error control). */
double modelStateNominal(size_t i);

/* After each accepted Co-Simulation step (RK4 substep): a chance to project the states (e.g. normalise a
 * quaternion). Not called in Model Exchange, where the importer owns the state vector. Not
 * needed with MODEL_DISCRETE_STEP. */
void modelAfterSubstep(ModelInstance *comp);

/* The Co-Simulation integrator's method and its step size or tolerances (checked by the model, e.g. in
 * modelExitInitialization); not needed with MODEL_DISCRETE_STEP. */
void modelSolverSettings(const ModelInstance *comp, SolverSettings *settings);

/* MODEL_TIME_EVENTS only: the earliest time > t at which the model's discrete variables change
 * (INFINITY: none); a function of t and the parameters only. */
double modelNextEventTime(const ModelInstance *comp, double t);
/* MODEL_TIME_EVENTS only: the discrete variables that hold from the current time on (what is due
 * at comp->s.time); called at the end of every accepted Co-Simulation step and in Model Exchange
 * event mode (fmi2NewDiscreteStates, fmi3UpdateDiscreteStates). Between two calls the derivatives
 * use the values it set, so a step that ends at an event time sees the values before it. Their
 * values at the start are the model's business (modelExitInitialization). */
void modelUpdateDiscreteStates(ModelInstance *comp);

#endif
