/*
 * fmi2Functions.c: the FMI 2.0 front end (generic). Every function starts
 * with the same guard (GUARD: null instance, the modes guard.h allows it;
 * messages name the function by its __func__), then maps FMI 2 types
 * onto the shared code of instance.c and cosimulation.c.
 */
#include <string.h>

#include "fmi2Functions.h"
#include "guard.h"
#include "model.h"

#define COMP ((ModelInstance *)c)

/* GUARD(Name): the start of a guarded function, checked against MASK_Name of guard.h */
#define GUARD(name) FMI_GUARD(COMP, name, fmi2Error)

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
    GUARD(SetDebugLogging);
    return toFmi2(setDebugLogging(COMP, __func__, loggingOn != fmi2False, nCategories, categories));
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
    logDebug(COMP, "%s", __func__);
    freeModelInstance(COMP);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    GUARD(SetupExperiment);
    if (stopTimeDefined && !(stopTime >= startTime)) {
        logError(COMP, "%s: stopTime = %g is before startTime = %g.", __func__, stopTime, startTime);
        return fmi2Error;
    }
    COMP->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    GUARD(EnterInitializationMode);
    return toFmi2(enterInitialization(COMP, COMP->s.time));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    GUARD(ExitInitializationMode);
    return toFmi2(exitInitialization(COMP));
}

fmi2Status fmi2Terminate(fmi2Component c) {
    GUARD(Terminate);
    COMP->s.state = Terminated;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    GUARD(Reset);
    resetModelInstance(COMP);
    return fmi2OK;
}

/* ------------------------------------------------------------------ */
/* variables                                                           */
/* ------------------------------------------------------------------ */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    if (!c) return fmi2Error;
    return toFmi2(getFloat64s(COMP, __func__, vr, nvr, value));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    if (!c) return fmi2Error;
    return toFmi2(setFloat64s(COMP, __func__, vr, nvr, value));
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
    bool *b = boolBuffer(COMP, __func__, nvr, value);
    if (!b) return fmi2Error;
    Status status = getBooleans(COMP, __func__, vr, nvr, b);
    if (status <= Warning)
        for (size_t i = 0; i < nvr; i++) value[i] = b[i] ? fmi2True : fmi2False;
    COMP->release(b);
    return toFmi2(status);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    if (!c) return fmi2Error;
    bool *b = boolBuffer(COMP, __func__, nvr, value);
    if (!b) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) b[i] = value[i] != fmi2False;
    Status status = setBooleans(COMP, __func__, vr, nvr, b);
    COMP->release(b);
    return toFmi2(status);
}
#else
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return noVariables(c, __func__, nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return noVariables(c, __func__, nvr);
}
#endif

#if MODEL_INT32
/* fmi2Integer is int32_t on every platform FMI 2 supports; the arrays are passed on as they are */
_Static_assert(_Generic((fmi2Integer *)0, int32_t *: 1, default: 0), "fmi2Integer must be int32_t");

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    if (!c) return fmi2Error;
    return toFmi2(getInt32s(COMP, __func__, vr, nvr, value));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    if (!c) return fmi2Error;
    return toFmi2(setInt32s(COMP, __func__, vr, nvr, value));
}
#else
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return noVariables(c, __func__, nvr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return noVariables(c, __func__, nvr);
}
#endif

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr;
    (void)value;
    return noVariables(c, __func__, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr;
    (void)value;
    return noVariables(c, __func__, nvr);
}

/* ------------------------------------------------------------------ */
/* FMU state                                                           */
/* ------------------------------------------------------------------ */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    GUARD(FMUState);
    return toFmi2(getState(COMP, (void **)FMUstate));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    GUARD(FMUState);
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
    GUARD(FMUState);
    if (!size) return fmi2Error;
    *size = serializedStateSize();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    GUARD(FMUState);
    return toFmi2(serializeState(COMP, FMUstate, (unsigned char *)serializedState, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    GUARD(FMUState);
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
    logError(COMP, "%s: not provided by this FMU (providesDirectionalDerivative=false).", __func__);
    return fmi2Error;
}

/* ------------------------------------------------------------------ */
/* Model Exchange                                                      */
/* ------------------------------------------------------------------ */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    GUARD(EnterEventMode);
    COMP->s.state = EventMode;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    GUARD(UpdateDiscreteStates);
    if (!eventInfo) {
        logError(COMP, "%s: null eventInfo.", __func__);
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
    GUARD(EnterContinuousTimeMode);
    COMP->s.state = ContinuousTimeMode;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    GUARD(CompletedIntegratorStep);
    if (enterEventMode) *enterEventMode = fmi2False;
    if (terminateSimulation) *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    if (!c) return fmi2Error;
    return toFmi2(setTimeChecked(COMP, __func__, time));
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    if (!c) return fmi2Error;
    return toFmi2(setContinuousStatesChecked(COMP, __func__, x, nx));
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    if (!c) return fmi2Error;
    return toFmi2(getDerivativesChecked(COMP, __func__, derivatives, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators;
    GUARD(GetEventIndicators);
    if (ni != 0) {
        logError(COMP, "%s: %zu indicators requested, this model has none.", __func__, ni);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    if (!c) return fmi2Error;
    return toFmi2(getContinuousStatesChecked(COMP, __func__, x, nx));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    if (!c) return fmi2Error;
    return toFmi2(getNominalsChecked(COMP, __func__, x_nominal, nx));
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
    logError(COMP, "%s: inputs are held over a step (canInterpolateInputs=false).", __func__);
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (!c) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    logError(COMP, "%s: not provided (maxOutputDerivativeOrder=0).", __func__);
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c) return fmi2Error;
    logDebug(COMP, "%s", __func__);
    return toFmi2(doStep(COMP, __func__, currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    if (!c) return fmi2Error;
    logError(COMP, "%s: fmi2DoStep always completes synchronously; there is no step to cancel.", __func__);
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    GUARD(GetStatus);
    if (!value) return fmi2Error;
    *value = fmi2OK; /* synchronous steps: the last one finished */
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    GUARD(GetStatus);
    if (!value) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) {
        logError(COMP, "%s: only fmi2LastSuccessfulTime is a Real status.", __func__);
        return fmi2Discard;
    }
    *value = COMP->s.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    GUARD(GetStatus);
    logError(COMP, "%s: there is no Integer status.", __func__);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    GUARD(GetStatus);
    if (!value) return fmi2Error;
    if (s != fmi2Terminated) {
        logError(COMP, "%s: only fmi2Terminated is a Boolean status.", __func__);
        return fmi2Discard;
    }
    *value = fmi2False; /* the model never asks to stop */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    GUARD(GetStatus);
    logError(COMP, "%s: there is no String status (steps are synchronous).", __func__);
    return fmi2Discard;
}
