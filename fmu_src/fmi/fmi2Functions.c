/*
 * fmi2Functions.c: the FMI 2.0 front end (generic). Every function starts
 * with the same guard (null instance, allowed mode), then maps FMI 2 types
 * onto the shared code of instance.c and cosimulation.c.
 */
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

#define COMP ((ModelInstance *)c)

#define GUARD(name, allowed)                                                                        \
    do {                                                                                            \
        if (!c) return fmi2Error;                                                                   \
        logDebug(COMP, "%s", name);                                                                 \
        if (checkState(COMP, name, (allowed)) > Warning) return fmi2Error;                          \
    } while (0)

static fmi2Status toFmi2(Status s) {
    switch (s) {
        case OK: return fmi2OK;
        case Warning: return fmi2Warning;
        case Discard: return fmi2Discard;
        case Error: return fmi2Error;
        default: return fmi2Fatal;
    }
}

static void forward2(const ModelInstance *comp, Status status, const char *category, const char *message) {
    fmi2CallbackLogger logger = (fmi2CallbackLogger)comp->logger;
    logger(comp->environment, comp->instanceName, toFmi2(status), category, message);
}

/* ------------------------------------------------------------------ */
/* common functions                                                    */
/* ------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    GUARD("fmi2SetDebugLogging", ANY_STATE);
    return toFmi2(setDebugLogging(COMP, "fmi2SetDebugLogging", loggingOn != fmi2False, nCategories, categories));
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger || !functions->allocateMemory || !functions->freeMemory) return NULL;
    const char *name = instanceName ? instanceName : "";
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: unknown fmuType.");
        return NULL;
    }
    if (fmuType == fmi2ModelExchange && !MODEL_EXCHANGE) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: this FMU has no Model Exchange interface (Co-Simulation only).");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, INSTANTIATION_TOKEN) != 0) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: the GUID does not match this FMU's modelDescription.xml.");
        return NULL;
    }
    ModelInstance *comp = createModelInstance(
        name, fmuType == fmi2ModelExchange ? ModelExchange : CoSimulation, 2, loggingOn != fmi2False,
        functions->componentEnvironment, (void (*)(void))functions->logger, forward2, functions->allocateMemory,
        functions->freeMemory);
    if (!comp) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: out of memory.");
        return NULL;
    }
    return comp;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    logDebug(COMP, "fmi2FreeInstance");
    freeModelInstance(COMP);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    GUARD("fmi2SetupExperiment", Instantiated);
    if (stopTimeDefined && !(stopTime >= startTime)) {
        logError(COMP, "fmi2SetupExperiment: stopTime = %g is before startTime = %g.", stopTime, startTime);
        return fmi2Error;
    }
    COMP->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    GUARD("fmi2EnterInitializationMode", Instantiated);
    return toFmi2(enterInitialization(COMP, COMP->s.time));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    GUARD("fmi2ExitInitializationMode", InitializationMode);
    return toFmi2(exitInitialization(COMP));
}

fmi2Status fmi2Terminate(fmi2Component c) {
    GUARD("fmi2Terminate", EventMode | ContinuousTimeMode | StepMode);
    COMP->s.state = Terminated;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    GUARD("fmi2Reset", ANY_STATE);
    resetModelInstance(COMP);
    return fmi2OK;
}

/* ------------------------------------------------------------------ */
/* variables                                                           */
/* ------------------------------------------------------------------ */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    if (!c) return fmi2Error;
    return toFmi2(getFloat64s(COMP, "fmi2GetReal", vr, nvr, value));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    if (!c) return fmi2Error;
    return toFmi2(setFloat64s(COMP, "fmi2SetReal", vr, nvr, value));
}

static fmi2Status noVariables(fmi2Component c, const char *function, size_t nvr) {
    if (!c) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    logError(COMP, "%s: this FMU has no variables of this type.", function);
    return fmi2Error;
}

#if MODEL_BOOLEAN
/* fmi2Boolean is an int: the array goes through one bool copy, so that it is checked and set as a whole
 * (as fmi2GetReal / fmi2SetReal), never element by element. */
static bool *boolBuffer(ModelInstance *comp, const char *function, size_t nvr, const void *value) {
    if (nvr > 0 && !value) {
        logError(comp, "%s: null value array.", function);
        return NULL;
    }
    bool *b = (bool *)comp->allocate(nvr > 0 ? nvr : 1, sizeof(bool));
    if (!b) logError(comp, "%s: out of memory (%zu values).", function, nvr);
    return b;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    if (!c) return fmi2Error;
    bool *b = boolBuffer(COMP, "fmi2GetBoolean", nvr, value);
    if (!b) return fmi2Error;
    Status status = getBooleans(COMP, "fmi2GetBoolean", vr, nvr, b);
    if (status <= Warning)
        for (size_t i = 0; i < nvr; i++) value[i] = b[i] ? fmi2True : fmi2False;
    COMP->release(b);
    return toFmi2(status);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    if (!c) return fmi2Error;
    bool *b = boolBuffer(COMP, "fmi2SetBoolean", nvr, value);
    if (!b) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) b[i] = value[i] != fmi2False;
    Status status = setBooleans(COMP, "fmi2SetBoolean", vr, nvr, b);
    COMP->release(b);
    return toFmi2(status);
}
#else
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return noVariables(c, "fmi2GetBoolean", nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return noVariables(c, "fmi2SetBoolean", nvr);
}
#endif

#if MODEL_INT32
/* fmi2Integer is int32_t on every platform FMI 2 supports; the arrays are passed on as they are */
_Static_assert(_Generic((fmi2Integer *)0, int32_t *: 1, default: 0), "fmi2Integer must be int32_t");

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    if (!c) return fmi2Error;
    return toFmi2(getInt32s(COMP, "fmi2GetInteger", vr, nvr, value));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    if (!c) return fmi2Error;
    return toFmi2(setInt32s(COMP, "fmi2SetInteger", vr, nvr, value));
}
#else
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return noVariables(c, "fmi2GetInteger", nvr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return noVariables(c, "fmi2SetInteger", nvr);
}
#endif

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr;
    (void)value;
    return noVariables(c, "fmi2GetString", nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr;
    (void)value;
    return noVariables(c, "fmi2SetString", nvr);
}

/* ------------------------------------------------------------------ */
/* FMU state                                                           */
/* ------------------------------------------------------------------ */

#define STATE_STATES (ANY_STATE & ~(unsigned int)ConfigurationMode)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    GUARD("fmi2GetFMUstate", STATE_STATES);
    return toFmi2(getState(COMP, (void **)FMUstate));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    GUARD("fmi2SetFMUstate", STATE_STATES);
    return toFmi2(setState(COMP, FMUstate));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    if (!c) return fmi2Error;
    if (!FMUstate) return fmi2OK;
    freeState(COMP, *FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate;
    GUARD("fmi2SerializedFMUstateSize", STATE_STATES);
    if (!size) return fmi2Error;
    *size = serializedStateSize();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    GUARD("fmi2SerializeFMUstate", STATE_STATES);
    return toFmi2(serializeState(COMP, FMUstate, (unsigned char *)serializedState, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    GUARD("fmi2DeSerializeFMUstate", STATE_STATES);
    return toFmi2(deserializeState(COMP, (const unsigned char *)serializedState, size, (void **)FMUstate));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    if (!c) return fmi2Error;
    logError(COMP, "fmi2GetDirectionalDerivative: not provided by this FMU (providesDirectionalDerivative=false).");
    return fmi2Error;
}

/* ------------------------------------------------------------------ */
/* Model Exchange                                                      */
/* ------------------------------------------------------------------ */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    GUARD("fmi2EnterEventMode", EventMode | ContinuousTimeMode);
    COMP->s.state = EventMode;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    GUARD("fmi2NewDiscreteStates", EventMode);
    if (!eventInfo) {
        logError(COMP, "fmi2NewDiscreteStates: null eventInfo.");
        return fmi2Error;
    }
    /* no state events and discrete variables that follow from time: the iteration ends at once */
    bool defined;
    eventUpdate(COMP, &defined, &eventInfo->nextEventTime);
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = defined ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    GUARD("fmi2EnterContinuousTimeMode", EventMode);
    COMP->s.state = ContinuousTimeMode;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    GUARD("fmi2CompletedIntegratorStep", ContinuousTimeMode);
    if (enterEventMode) *enterEventMode = fmi2False;
    if (terminateSimulation) *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    if (!c) return fmi2Error;
    return toFmi2(setTimeChecked(COMP, "fmi2SetTime", time));
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    if (!c) return fmi2Error;
    return toFmi2(setContinuousStatesChecked(COMP, "fmi2SetContinuousStates", x, nx));
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    if (!c) return fmi2Error;
    return toFmi2(getDerivativesChecked(COMP, "fmi2GetDerivatives", derivatives, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators;
    GUARD("fmi2GetEventIndicators", InitializationMode | EventMode | ContinuousTimeMode | Terminated);
    if (ni != 0) {
        logError(COMP, "fmi2GetEventIndicators: %zu indicators requested, this model has none.", ni);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    if (!c) return fmi2Error;
    return toFmi2(getContinuousStatesChecked(COMP, "fmi2GetContinuousStates", x, nx));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    if (!c) return fmi2Error;
    return toFmi2(getNominalsChecked(COMP, "fmi2GetNominalsOfContinuousStates", x_nominal, nx));
}

/* ------------------------------------------------------------------ */
/* Co-Simulation                                                       */
/* ------------------------------------------------------------------ */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (!c) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    logError(COMP, "fmi2SetRealInputDerivatives: inputs are held over a step (canInterpolateInputs=false).");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (!c) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    logError(COMP, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder=0).");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c) return fmi2Error;
    logDebug(COMP, "fmi2DoStep");
    return toFmi2(doStep(COMP, "fmi2DoStep", currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    if (!c) return fmi2Error;
    logError(COMP, "fmi2CancelStep: fmi2DoStep always completes synchronously; there is no step to cancel.");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    GUARD("fmi2GetStatus", StepMode | Terminated);
    if (!value) return fmi2Error;
    *value = fmi2OK; /* synchronous steps: the last one finished */
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    GUARD("fmi2GetRealStatus", StepMode | Terminated);
    if (!value) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) {
        logError(COMP, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is a Real status.");
        return fmi2Discard;
    }
    *value = COMP->s.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    GUARD("fmi2GetIntegerStatus", StepMode | Terminated);
    logError(COMP, "fmi2GetIntegerStatus: there is no Integer status.");
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    GUARD("fmi2GetBooleanStatus", StepMode | Terminated);
    if (!value) return fmi2Error;
    if (s != fmi2Terminated) {
        logError(COMP, "fmi2GetBooleanStatus: only fmi2Terminated is a Boolean status.");
        return fmi2Discard;
    }
    *value = fmi2False; /* the model never asks to stop */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    GUARD("fmi2GetStringStatus", StepMode | Terminated);
    logError(COMP, "fmi2GetStringStatus: there is no String status (steps are synchronous).");
    return fmi2Discard;
}
