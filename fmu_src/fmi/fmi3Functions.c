/*
 * fmi3Functions.c: the FMI 3.0 front end (generic): Model Exchange (unless
 * MODEL_EXCHANGE is 0) and Co-Simulation (without event mode), scalar
 * Float64, Boolean and (MODEL_INT32) Int32 variables. Every function starts
 * with the same guard (GUARD: null instance, the modes guard.h allows it;
 * messages name the function by its __func__).
 */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "guard.h"
#include "model.h"

#define COMP ((ModelInstance *)instance)

/* GUARD(Name): the start of a guarded function, checked against MASK_Name of guard.h */
#define GUARD(name) FMI_GUARD(COMP, name, fmi3Error)

static fmi3Status toFmi3(Status s) {
    switch (s) {
        case OK: return fmi3OK;
        case Warning: return fmi3Warning;
        case Discard: return fmi3Discard;
        case Error: return fmi3Error;
        default: return fmi3Fatal;
    }
}

static void forward3(const ModelInstance *comp, Status status, const char *category, const char *message) {
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)comp->logger;
    logger(comp->environment, toFmi3(status), category, message);
}

static void *allocate3(size_t nobj, size_t size) { return calloc(nobj, size); }
static void release3(void *p) { free(p); }

static fmi3Status unsupported(fmi3Instance instance, const char *function, const char *why) {
    if (!instance) return fmi3Error;
    logError(COMP, "%s: %s", function, why);
    return fmi3Error;
}

/* ------------------------------------------------------------------ */
/* common functions                                                    */
/* ------------------------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    GUARD(SetDebugLogging);
    return toFmi3(setDebugLogging(COMP, __func__, loggingOn, nCategories, categories));
}

static fmi3Instance instantiate(fmi3String instanceName, InterfaceType type, fmi3String instantiationToken,
                                fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                fmi3LogMessageCallback logMessage) {
    if (!logMessage) return NULL;
    if (!instantiationToken || strcmp(instantiationToken, INSTANTIATION_TOKEN) != 0) {
        logMessage(env, fmi3Error, "logStatusError",
                   "fmi3Instantiate: the instantiationToken does not match this FMU's modelDescription.xml.");
        return NULL;
    }
    ModelInstance *comp = createModelInstance(instanceName, type, 3, loggingOn, env, (void (*)(void))logMessage,
                                              forward3, allocate3, release3);
    if (!comp) logMessage(env, fmi3Error, "logStatusError", "fmi3Instantiate: out of memory.");
    return comp;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath;
    (void)visible;
    if (!MODEL_EXCHANGE) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateModelExchange: this FMU has no Model Exchange interface (Co-Simulation only).");
        return NULL;
    }
    return instantiate(instanceName, ModelExchange, instantiationToken, loggingOn, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed; /* steps never return early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    if (eventModeUsed) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: eventModeUsed = true, but this FMU has no event mode "
                       "(hasEventMode=false).");
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: this FMU offers no intermediate variables.");
        return NULL;
    }
    return instantiate(instanceName, CoSimulation, instantiationToken, loggingOn, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU supports Model Exchange and Co-Simulation only.");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (!instance) return;
    logDebug(COMP, "%s", __func__);
    freeModelInstance(COMP);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    GUARD(EnterInitializationMode);
    if (stopTimeDefined && !(stopTime >= startTime)) {
        logError(COMP, "%s: stopTime = %g is before startTime = %g.", __func__, stopTime, startTime);
        return fmi3Error;
    }
    return toFmi3(enterInitialization(COMP, startTime));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    GUARD(ExitInitializationMode);
    return toFmi3(exitInitialization(COMP));
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    GUARD(EnterEventMode);
    if (COMP->type != ModelExchange) return unsupported(instance, __func__, "no event mode in Co-Simulation.");
    COMP->s.state = EventMode;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    GUARD(Terminate);
    COMP->s.state = Terminated;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    GUARD(Reset);
    resetModelInstance(COMP);
    return fmi3OK;
}

/* ------------------------------------------------------------------ */
/* variables                                                           */
/* ------------------------------------------------------------------ */

static bool scalarCounts(fmi3Instance instance, const char *function, size_t nvr, size_t nValues) {
    if (nvr != nValues) {
        logError(COMP, "%s: %zu value references but %zu values (all variables are scalars).", function, nvr,
                 nValues);
        return false;
    }
    return true;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    if (!instance) return fmi3Error;
    if (!scalarCounts(instance, __func__, nValueReferences, nValues)) return fmi3Error;
    return toFmi3(getFloat64s(COMP, __func__, valueReferences, nValueReferences, values));
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    if (!instance) return fmi3Error;
    if (!scalarCounts(instance, __func__, nValueReferences, nValues)) return fmi3Error;
    return toFmi3(setFloat64s(COMP, __func__, valueReferences, nValueReferences, values));
}

#if MODEL_BOOLEAN
fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Boolean values[], size_t nValues) {
    if (!instance) return fmi3Error;
    if (!scalarCounts(instance, __func__, nValueReferences, nValues)) return fmi3Error;
    return toFmi3(getBooleans(COMP, __func__, valueReferences, nValueReferences, values));
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Boolean values[], size_t nValues) {
    if (!instance) return fmi3Error;
    if (!scalarCounts(instance, __func__, nValueReferences, nValues)) return fmi3Error;
    return toFmi3(setBooleans(COMP, __func__, valueReferences, nValueReferences, values));
}
#endif

#if MODEL_INT32
fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int32 values[], size_t nValues) {
    if (!instance) return fmi3Error;
    if (!scalarCounts(instance, __func__, nValueReferences, nValues)) return fmi3Error;
    return toFmi3(getInt32s(COMP, __func__, valueReferences, nValueReferences, values));
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int32 values[], size_t nValues) {
    if (!instance) return fmi3Error;
    if (!scalarCounts(instance, __func__, nValueReferences, nValues)) return fmi3Error;
    return toFmi3(setInt32s(COMP, __func__, valueReferences, nValueReferences, values));
}
#endif

static fmi3Status noVariables(fmi3Instance instance, const char *function, size_t nvr) {
    if (!instance) return fmi3Error;
    if (nvr == 0) return fmi3OK;
    logError(COMP, "%s: this FMU has no variables of this type.", function);
    return fmi3Error;
}

/* the types this model does not use: a call with variables is an error */
#define NO_GET(name, T)                                                                             \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference valueReferences[],              \
                    size_t nValueReferences, T values[], size_t nValues) {                          \
        (void)valueReferences;                                                                      \
        (void)values;                                                                               \
        (void)nValues;                                                                              \
        return noVariables(instance, __func__, nValueReferences);                                   \
    }
#define NO_SET(name, T)                                                                             \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference valueReferences[],              \
                    size_t nValueReferences, const T values[], size_t nValues) {                    \
        (void)valueReferences;                                                                      \
        (void)values;                                                                               \
        (void)nValues;                                                                              \
        return noVariables(instance, __func__, nValueReferences);                                   \
    }

NO_GET(fmi3GetFloat32, fmi3Float32)
NO_GET(fmi3GetInt8, fmi3Int8)
NO_GET(fmi3GetUInt8, fmi3UInt8)
NO_GET(fmi3GetInt16, fmi3Int16)
NO_GET(fmi3GetUInt16, fmi3UInt16)
#if !MODEL_BOOLEAN
NO_GET(fmi3GetBoolean, fmi3Boolean)
NO_SET(fmi3SetBoolean, fmi3Boolean)
#endif
#if !MODEL_INT32
NO_GET(fmi3GetInt32, fmi3Int32)
NO_SET(fmi3SetInt32, fmi3Int32)
#endif
NO_GET(fmi3GetUInt32, fmi3UInt32)
NO_GET(fmi3GetInt64, fmi3Int64)
NO_GET(fmi3GetUInt64, fmi3UInt64)
NO_GET(fmi3GetString, fmi3String)
NO_SET(fmi3SetFloat32, fmi3Float32)
NO_SET(fmi3SetInt8, fmi3Int8)
NO_SET(fmi3SetUInt8, fmi3UInt8)
NO_SET(fmi3SetInt16, fmi3Int16)
NO_SET(fmi3SetUInt16, fmi3UInt16)
NO_SET(fmi3SetUInt32, fmi3UInt32)
NO_SET(fmi3SetInt64, fmi3Int64)
NO_SET(fmi3SetUInt64, fmi3UInt64)
NO_SET(fmi3SetString, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return noVariables(instance, __func__, nValueReferences);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return noVariables(instance, __func__, nValueReferences);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[]) {
    (void)valueReferences;
    (void)values;
    return noVariables(instance, __func__, nValueReferences);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[]) {
    (void)valueReferences;
    (void)values;
    return noVariables(instance, __func__, nValueReferences);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference;
    (void)nDependencies;
    return unsupported(instance, __func__,
                       "dependencies are not declared (every unknown may depend on every known).");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return unsupported(instance, __func__,
                       "dependencies are not declared (every unknown may depend on every known).");
}

/* ------------------------------------------------------------------ */
/* FMU state                                                           */
/* ------------------------------------------------------------------ */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    GUARD(FMUState);
    return toFmi3(getState(COMP, (void **)FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    GUARD(FMUState);
    return toFmi3(setState(COMP, FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    if (!instance) return fmi3Error;
    if (!FMUState) return fmi3OK;
    freeState(COMP, *FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    (void)FMUState;
    GUARD(FMUState);
    if (!size) return fmi3Error;
    *size = serializedStateSize();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    GUARD(FMUState);
    return toFmi3(serializeState(COMP, FMUState, serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    GUARD(FMUState);
    return toFmi3(deserializeState(COMP, serializedState, size, (void **)FMUState));
}

/* ------------------------------------------------------------------ */
/* derivatives, configuration, clocks: not provided                    */
/* ------------------------------------------------------------------ */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, __func__,
                       "not provided by this FMU (providesDirectionalDerivatives=false).");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, __func__,
                       "not provided by this FMU (providesAdjointDerivatives=false).");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, __func__, "this FMU has no structural parameters.");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, __func__, "this FMU has no structural parameters.");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences;
    (void)intervals;
    (void)qualifiers;
    return noVariables(instance, __func__, nValueReferences);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences;
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    return noVariables(instance, __func__, nValueReferences);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    (void)valueReferences;
    (void)shifts;
    return noVariables(instance, __func__, nValueReferences);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)valueReferences;
    (void)counters;
    (void)resolutions;
    return noVariables(instance, __func__, nValueReferences);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    (void)valueReferences;
    (void)intervals;
    return noVariables(instance, __func__, nValueReferences);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)valueReferences;
    (void)counters;
    (void)resolutions;
    return noVariables(instance, __func__, nValueReferences);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)valueReferences;
    (void)shifts;
    return noVariables(instance, __func__, nValueReferences);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    (void)valueReferences;
    (void)counters;
    (void)resolutions;
    return noVariables(instance, __func__, nValueReferences);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    GUARD(EvaluateDiscreteStates);
    return fmi3OK; /* there are no discrete states */
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    GUARD(UpdateDiscreteStates);
    bool defined;
    double next;
    eventUpdate(COMP, &defined, &next);
    if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = false;
    if (terminateSimulation) *terminateSimulation = false;
    if (nominalsOfContinuousStatesChanged) *nominalsOfContinuousStatesChanged = false;
    if (valuesOfContinuousStatesChanged) *valuesOfContinuousStatesChanged = false;
    if (nextEventTimeDefined) *nextEventTimeDefined = defined;
    if (nextEventTime) *nextEventTime = next;
    return fmi3OK;
}

/* ------------------------------------------------------------------ */
/* Model Exchange                                                      */
/* ------------------------------------------------------------------ */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    GUARD(EnterContinuousTimeMode);
    COMP->s.state = ContinuousTimeMode;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    GUARD(CompletedIntegratorStep);
    if (enterEventMode) *enterEventMode = false;
    if (terminateSimulation) *terminateSimulation = false;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    if (!instance) return fmi3Error;
    return toFmi3(setTimeChecked(COMP, __func__, time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    if (!instance) return fmi3Error;
    return toFmi3(setContinuousStatesChecked(COMP, __func__, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    if (!instance) return fmi3Error;
    return toFmi3(
        getDerivativesChecked(COMP, __func__, derivatives, nContinuousStates));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    (void)eventIndicators;
    GUARD(GetEventIndicators);
    if (nEventIndicators != 0) {
        logError(COMP, "%s: %zu indicators requested, this model has none.", __func__, nEventIndicators);
        return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    if (!instance) return fmi3Error;
    return toFmi3(getContinuousStatesChecked(COMP, __func__, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates) {
    if (!instance) return fmi3Error;
    return toFmi3(getNominalsChecked(COMP, __func__, nominals, nContinuousStates));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    GUARD(GetNumberOf);
    if (!nEventIndicators) return fmi3Error;
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    GUARD(GetNumberOf);
    if (!nContinuousStates) return fmi3Error;
    *nContinuousStates = NX;
    return fmi3OK;
}

/* ------------------------------------------------------------------ */
/* Co-Simulation                                                       */
/* ------------------------------------------------------------------ */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    return unsupported(instance, __func__, "no event mode in Co-Simulation (hasEventMode=false).");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    (void)valueReferences;
    (void)orders;
    (void)values;
    (void)nValues;
    if (!instance) return fmi3Error;
    if (nValueReferences == 0) return fmi3OK;
    return unsupported(instance, __func__, "not provided (maxOutputDerivativeOrder=0).");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!instance) return fmi3Error;
    logDebug(COMP, "%s", __func__);
    Status status = doStep(COMP, __func__, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = false;
    if (terminateSimulation) *terminateSimulation = false;
    if (earlyReturn) *earlyReturn = false;
    if (lastSuccessfulTime) *lastSuccessfulTime = COMP->s.time;
    return toFmi3(status);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference;
    (void)activationTime;
    return unsupported(instance, __func__, "Scheduled Execution is not supported.");
}
