/*
 * instance.c: what FMI 2 and FMI 3 share (generic, no model knowledge):
 * instance life cycle, logging, the mode and variable checks, FMU state.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "guard.h"
#include "model.h"

/* ------------------------------------------------------------------ */
/* life cycle                                                          */
/* ------------------------------------------------------------------ */

ModelInstance *createModelInstance(const char *instanceName, InterfaceType type, int fmiVersion,
                                   bool loggingOn, void *environment, void (*logger)(void),
                                   LogForward forward, void *(*allocate)(size_t, size_t),
                                   void (*release)(void *)) {
    ModelInstance *comp = (ModelInstance *)allocate(1, sizeof(ModelInstance));
    if (!comp) return NULL;
    memset(comp, 0, sizeof(ModelInstance));
    const char *name = instanceName ? instanceName : "";
    size_t len = strlen(name) + 1;
    comp->instanceName = (char *)allocate(len, 1);
    if (!comp->instanceName) {
        release(comp);
        return NULL;
    }
    memcpy(comp->instanceName, name, len);
    comp->type = type;
    comp->fmiVersion = fmiVersion;
    comp->loggingOn = loggingOn;
    comp->environment = environment;
    comp->logger = logger;
    comp->forward = forward;
    comp->allocate = allocate;
    comp->release = release;
    resetModelInstance(comp);
    return comp;
}

void freeModelInstance(ModelInstance *comp) {
    if (!comp) return;
#if MODEL_WORKSPACE_MEMORY
    modelReleaseWorkspace(comp);
#endif
    void (*release)(void *) = comp->release;
    release(comp->instanceName);
    release(comp);
}

void resetModelInstance(ModelInstance *comp) {
#if MODEL_WORKSPACE_MEMORY
    modelReleaseWorkspace(comp);
#endif
    memset(&comp->s, 0, sizeof(comp->s));
    comp->s.time = 0.0;
    comp->s.state = Instantiated;
    comp->s.valuesValid = false;
    modelSetStartValues(comp);
}

/* ------------------------------------------------------------------ */
/* logging                                                             */
/* ------------------------------------------------------------------ */

static void logv(const ModelInstance *comp, Status status, const char *category, const char *fmt,
                 va_list args) {
    if (!comp || !comp->forward || !comp->logger) return;
    char message[1024];
    vsnprintf(message, sizeof(message), fmt, args);
    /* an FMI 2 logger treats the message as a format string: keep it free of conversions */
    for (char *c = message; *c; c++)
        if (*c == '%') *c = '#';
    comp->forward(comp, status, category, message);
}

void logError(const ModelInstance *comp, const char *fmt, ...) {
    va_list args;
    va_start(args, fmt);
    logv(comp, Error, "logStatusError", fmt, args);
    va_end(args);
}

void logWarning(const ModelInstance *comp, const char *fmt, ...) {
    va_list args;
    va_start(args, fmt);
    logv(comp, Warning, "logStatusWarning", fmt, args);
    va_end(args);
}

void logDebug(const ModelInstance *comp, const char *fmt, ...) {
    if (!comp || !comp->loggingOn) return;
    va_list args;
    va_start(args, fmt);
    logv(comp, OK, "logDebug", fmt, args);
    va_end(args);
}

Status setDebugLogging(ModelInstance *comp, const char *function, bool loggingOn, size_t nCategories,
                       const char *const categories[]) {
    bool debug = loggingOn && nCategories == 0;
    for (size_t i = 0; i < nCategories; i++) {
        const char *cat = categories ? categories[i] : NULL;
        if (!cat || (strcmp(cat, "logDebug") && strcmp(cat, "logStatusError") && strcmp(cat, "logStatusWarning"))) {
            logError(comp, "%s: unknown log category \"%s\".", function, cat ? cat : "(null)");
            return Error;
        }
        if (!strcmp(cat, "logDebug") && loggingOn) debug = true;
    }
    comp->loggingOn = debug;
    return OK;
}

const char *stateName(ModelState state) {
    switch (state) {
        case StartAndEnd: return "StartAndEnd";
        case ConfigurationMode: return "ConfigurationMode";
        case Instantiated: return "Instantiated";
        case InitializationMode: return "InitializationMode";
        case EventMode: return "EventMode";
        case ContinuousTimeMode: return "ContinuousTimeMode";
        case StepMode: return "StepMode";
        case Terminated: return "Terminated";
    }
    return "unknown";
}

Status checkState(const ModelInstance *comp, const char *function, unsigned int allowedStates) {
    if (((unsigned int)comp->s.state & allowedStates) == 0u) {
        logError(comp, "%s must not be called in state %s.", function, stateName(comp->s.state));
        return Error;
    }
    return OK;
}

/* ------------------------------------------------------------------ */
/* variable access                                                     */
/* ------------------------------------------------------------------ */

static const char *causalityName(uint8_t c) {
    switch (c) {
        case CausalityParameter: return "parameter";
        case CausalityCalculatedParameter: return "calculated parameter";
        case CausalityInput: return "input";
        case CausalityOutput: return "output";
        case CausalityLocal: return "local variable";
        case CausalityIndependent: return "independent variable";
        default: return "variable";
    }
}

static const char *variabilityName(uint8_t v) {
    switch (v) {
        case VariabilityConstant: return "constant";
        case VariabilityFixed: return "fixed";
        case VariabilityTunable: return "tunable";
        case VariabilityDiscrete: return "discrete";
        case VariabilityContinuous: return "continuous";
        default: return "unknown";
    }
}

static const char *typeName(VariableType type) {
    switch (type) {
        case TypeFloat64: return "Float64/Real";
        case TypeInt32: return "Int32/Integer";
        default: return "Boolean";
    }
}

static Status checkReference(const ModelInstance *comp, const char *function, ValueReference vr,
                             VariableType type) {
    if (vr >= N_VARIABLES) {
        logError(comp, "%s: unknown value reference %u (this model has 0..%u).", function, (unsigned)vr,
                 (unsigned)(N_VARIABLES - 1));
        return Error;
    }
    if (MODEL_VARIABLES[vr].type != type) {
        logError(comp, "%s: value reference %u (%s) is not of type %s.", function, (unsigned)vr,
                 MODEL_VARIABLES[vr].name, typeName(type));
        return Error;
    }
    return OK;
}

/* The FMI rules for which variables may be set in which mode (FMI 2.0.4 §3.2.3 / §4.2.4,
 * FMI 3.0 §3.2): before and during initialization every non-constant variable with a
 * start value (initial exact or approx, and inputs); afterwards inputs and tunable
 * parameters, in continuous-time mode only continuous inputs. */
static Status checkSettable(const ModelInstance *comp, const char *function, ValueReference vr) {
    const VariableInfo *v = &MODEL_VARIABLES[vr];
    bool ok = false;
    switch (comp->s.state) {
        case Instantiated:
        case InitializationMode:
            ok = v->variability != VariabilityConstant &&
                 (v->causality == CausalityInput ||
                  (v->causality != CausalityIndependent &&
                   (v->initial == InitialExact || v->initial == InitialApprox)));
            break;
        case EventMode:
        case StepMode:
            ok = v->causality == CausalityInput ||
                 (v->causality == CausalityParameter && v->variability == VariabilityTunable);
            break;
        case ContinuousTimeMode:
            ok = v->causality == CausalityInput && v->variability == VariabilityContinuous;
            break;
        default:
            ok = false;
    }
    if (!ok) {
        logError(comp, "%s: %s \"%s\" (variability %s) cannot be set in state %s.", function,
                 causalityName(v->causality), v->name, variabilityName(v->variability),
                 stateName(comp->s.state));
        return Error;
    }
    return OK;
}

static Status ensureValues(ModelInstance *comp) {
    if (comp->s.valuesValid) return OK;
    Status status = modelCalculateValues(comp);
    if (status <= Warning) comp->s.valuesValid = true;
    return status;
}

/* The checks every get/set call shares: the mode, the arrays, and each value reference
 * (known, of this type, and, when setting, settable in this mode). */
static Status checkAccess(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                          const void *values, VariableType type, bool setting) {
    if (checkState(comp, function, setting ? MASK_SetValues : MASK_GetValues) > Warning) return Error;
    if (n > 0 && (!vr || !values)) {
        logError(comp, "%s: null array argument.", function);
        return Error;
    }
    for (size_t i = 0; i < n; i++) {
        if (checkReference(comp, function, vr[i], type) > Warning) return Error;
        if (setting && checkSettable(comp, function, vr[i]) > Warning) return Error;
    }
    return OK;
}

/* In a set function: the model takes values[0..n) of vr[] one by one (up to the first error, the worst
 * status in `status`); the computed values are stale after it. */
#define SET_EACH(modelSet)                                                                          \
    do {                                                                                            \
        for (size_t i = 0; i < n && status <= Warning; i++) {                                       \
            Status s_ = modelSet(comp, vr[i], values[i]);                                           \
            if (s_ > status) status = s_;                                                           \
        }                                                                                           \
        comp->s.valuesValid = false;                                                                \
    } while (0)

static Status nonFiniteOutput(const ModelInstance *comp, const char *function, ValueReference vr, double value) {
    logError(comp, "%s: output \"%s\" = %g at t = %.9g s is not a finite number (the model's inputs or "
                   "parameters are out of its range); no value is handed out.",
             function, MODEL_VARIABLES[vr].name, value, comp->s.time);
    return Error;
}

Status checkOutputsFinite(const ModelInstance *comp, const char *function) {
    for (ValueReference vr = 1; vr < N_VARIABLES; vr++) {
        if (MODEL_VARIABLES[vr].type != TypeFloat64 || MODEL_VARIABLES[vr].causality != CausalityOutput) continue;
        const double value = modelGetFloat64(comp, vr);
        if (!isfinite(value)) return nonFiniteOutput(comp, function, vr, value);
    }
    return OK;
}

Status getFloat64s(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                   double values[]) {
    if (checkAccess(comp, function, vr, n, values, TypeFloat64, false) > Warning) return Error;
    Status status = ensureValues(comp);
    if (status > Warning) return status;
    for (size_t i = 0; i < n; i++) {
        const double value = vr[i] == 0 ? comp->s.time : modelGetFloat64(comp, vr[i]);
        if (!isfinite(value) && MODEL_VARIABLES[vr[i]].causality == CausalityOutput)
            return nonFiniteOutput(comp, function, vr[i], value);
        values[i] = value;
    }
    return status;
}

Status setFloat64s(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                   const double values[]) {
    if (checkAccess(comp, function, vr, n, values, TypeFloat64, true) > Warning) return Error;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(values[i])) {
            logError(comp, "%s: %s \"%s\" = %g is not a finite number; the value was rejected.", function,
                     causalityName(MODEL_VARIABLES[vr[i]].causality), MODEL_VARIABLES[vr[i]].name, values[i]);
            return Error;
        }
    }
    Status status = OK;
    SET_EACH(modelSetFloat64);
    return status;
}

#if MODEL_BOOLEAN
Status getBooleans(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                   bool values[]) {
    if (checkAccess(comp, function, vr, n, values, TypeBoolean, false) > Warning) return Error;
    Status status = ensureValues(comp);
    if (status > Warning) return status;
    for (size_t i = 0; i < n; i++) values[i] = modelGetBoolean(comp, vr[i]);
    return status;
}

Status setBooleans(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                   const bool values[]) {
    if (checkAccess(comp, function, vr, n, values, TypeBoolean, true) > Warning) return Error;
    Status status = OK;
    SET_EACH(modelSetBoolean);
    return status;
}
#endif

#if MODEL_INT32
Status getInt32s(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                 int32_t values[]) {
    if (checkAccess(comp, function, vr, n, values, TypeInt32, false) > Warning) return Error;
    Status status = ensureValues(comp);
    if (status > Warning) return status;
    for (size_t i = 0; i < n; i++) values[i] = modelGetInt32(comp, vr[i]);
    return status;
}

Status setInt32s(ModelInstance *comp, const char *function, const ValueReference vr[], size_t n,
                 const int32_t values[]) {
    if (checkAccess(comp, function, vr, n, values, TypeInt32, true) > Warning) return Error;
    Status status = OK;
    SET_EACH(modelSetInt32);
    return status;
}
#endif

/* ------------------------------------------------------------------ */
/* mode transitions                                                    */
/* ------------------------------------------------------------------ */

Status enterInitialization(ModelInstance *comp, double startTime) {
    if (!isfinite(startTime)) {
        logError(comp, "start time %g is not a finite number.", startTime);
        return Error;
    }
    comp->s.time = startTime;
    comp->s.state = InitializationMode;
    comp->s.valuesValid = false;
    modelEnterInitialization(comp, startTime);
    return OK;
}

Status exitInitialization(ModelInstance *comp) {
    Status status = modelExitInitialization(comp);
    if (status > Warning) return status; /* stays in initialization mode: parameters can be fixed */
    comp->s.state = comp->type == ModelExchange ? EventMode : StepMode;
    comp->s.valuesValid = false;
    return status;
}

/* ------------------------------------------------------------------ */
/* FMU state                                                           */
/* ------------------------------------------------------------------ */

/* serialized form: magic, format version, payload size, token hash, payload checksum, payload */
#define STATE_MAGIC 0x53544154u /* "STAT" */
#define STATE_FORMAT 2u

typedef struct {
    uint32_t magic;
    uint32_t format;
    uint64_t size;
    uint64_t token;
    uint64_t checksum; /* FNV-1a 64 of the payload: damaged or forged bytes are refused */
} StateHeader;

#define FNV_OFFSET 1469598103934665603ull
#define FNV_PRIME 1099511628211ull

static uint64_t fnv1a(uint64_t h, const unsigned char *bytes, size_t n) {
    for (size_t i = 0; i < n; i++) {
        h ^= bytes[i];
        h *= FNV_PRIME;
    }
    return h;
}

static uint64_t tokenHash(void) {
    /* FNV-1a of the instantiation token: a state only fits the same model build */
    return fnv1a(FNV_OFFSET, (const unsigned char *)INSTANTIATION_TOKEN, strlen(INSTANTIATION_TOKEN));
}

Status getState(ModelInstance *comp, void **state) {
    if (!state) {
        logError(comp, "get FMU state: null state pointer.");
        return Error;
    }
    InstanceState *copy = (InstanceState *)*state;
    if (!copy) {
        copy = (InstanceState *)comp->allocate(1, sizeof(InstanceState));
        if (!copy) {
            logError(comp, "get FMU state: out of memory (%zu bytes).", sizeof(InstanceState));
            return Error;
        }
    }
    memcpy(copy, &comp->s, sizeof(InstanceState));
    *state = copy;
    return OK;
}

Status setState(ModelInstance *comp, const void *state) {
    if (!state) {
        logError(comp, "set FMU state: null state.");
        return Error;
    }
    memcpy(&comp->s, state, sizeof(InstanceState));
    return OK;
}

void freeState(ModelInstance *comp, void *state) {
    if (state) comp->release(state);
}

size_t serializedStateSize(void) { return sizeof(StateHeader) + sizeof(InstanceState); }

Status serializeState(ModelInstance *comp, const void *state, unsigned char *buffer, size_t size) {
    if (!state || !buffer) {
        logError(comp, "serialize FMU state: null argument.");
        return Error;
    }
    if (size < serializedStateSize()) {
        logError(comp, "serialize FMU state: buffer of %zu bytes is smaller than the state (%zu bytes).", size,
                 serializedStateSize());
        return Error;
    }
    StateHeader header = {STATE_MAGIC, STATE_FORMAT, sizeof(InstanceState), tokenHash(),
                          fnv1a(FNV_OFFSET, (const unsigned char *)state, sizeof(InstanceState))};
    memcpy(buffer, &header, sizeof(header));
    memcpy(buffer + sizeof(header), state, sizeof(InstanceState));
    return OK;
}

/* Whether the payload of serialized bytes has the checksum of their header (logs why not). */
static Status checkChecksum(ModelInstance *comp, const StateHeader *header, const unsigned char *payload) {
    const uint64_t checksum = fnv1a(FNV_OFFSET, payload, sizeof(InstanceState));
    if (checksum == header->checksum) return OK;
    logError(comp, "deserialize FMU state: the checksum of its %zu bytes of data does not match (0x%016llx, "
                   "the header says 0x%016llx): the state is damaged and was refused.",
             sizeof(InstanceState), (unsigned long long)checksum, (unsigned long long)header->checksum);
    return Error;
}

Status deserializeState(ModelInstance *comp, const unsigned char *buffer, size_t size, void **state) {
    if (!buffer || !state) {
        logError(comp, "deserialize FMU state: null argument.");
        return Error;
    }
    StateHeader header;
    if (size != serializedStateSize()) {
        logError(comp, "deserialize FMU state: %zu bytes given, a state of this FMU has %zu.", size,
                 serializedStateSize());
        return Error;
    }
    memcpy(&header, buffer, sizeof(header));
    if (header.magic != STATE_MAGIC || header.format != STATE_FORMAT || header.size != sizeof(InstanceState) ||
        header.token != tokenHash()) {
        logError(comp, "deserialize FMU state: the bytes are not a state of this FMU build (token %s).",
                 INSTANTIATION_TOKEN);
        return Error;
    }
    const unsigned char *payload = buffer + sizeof(header);
#if MODEL_CHECK_STATE
    /* checked in a copy of its own, so that a refused state leaves the caller's untouched; the model's
     * check (made for bytes of any origin) comes first, so that a state it refuses gets its reason */
    InstanceState *copy = (InstanceState *)comp->allocate(1, sizeof(InstanceState));
    if (!copy) {
        logError(comp, "deserialize FMU state: out of memory.");
        return Error;
    }
    memcpy(copy, payload, sizeof(InstanceState));
    if (modelCheckState(comp, &copy->data) > Warning || checkChecksum(comp, &header, payload) > Warning) {
        comp->release(copy);
        return Error;
    }
    if (*state) {
        memcpy(*state, copy, sizeof(InstanceState));
        comp->release(copy);
        copy = (InstanceState *)*state;
    }
#else
    if (checkChecksum(comp, &header, payload) > Warning) return Error;
    InstanceState *copy = (InstanceState *)*state;
    if (!copy) {
        copy = (InstanceState *)comp->allocate(1, sizeof(InstanceState));
        if (!copy) {
            logError(comp, "deserialize FMU state: out of memory.");
            return Error;
        }
    }
    memcpy(copy, payload, sizeof(InstanceState));
#endif
    *state = copy;
    return OK;
}

/* ------------------------------------------------------------------ */
/* Model Exchange                                                      */
/* ------------------------------------------------------------------ */

#if MODEL_EXCHANGE

/* Mode and size check of a state-vector argument. */
static Status checkVector(const ModelInstance *comp, const char *function, unsigned int allowed, const void *v,
                          size_t nx, const char *what) {
    if (checkState(comp, function, allowed) > Warning) return Error;
    if (nx != NX || (nx > 0 && !v)) {
        logError(comp, "%s: %zu %s, this model has %d states.", function, nx, what, NX);
        return Error;
    }
    return OK;
}

Status getContinuousStatesChecked(ModelInstance *comp, const char *function, double x[], size_t nx) {
    if (checkVector(comp, function, MASK_GetContinuousStates, x, nx, "states requested") > Warning) return Error;
    modelGetContinuousStates(comp, x);
    return OK;
}

Status setContinuousStatesChecked(ModelInstance *comp, const char *function, const double x[], size_t nx) {
    if (checkVector(comp, function, MASK_SetContinuousStates, x, nx, "states given") > Warning) return Error;
    for (size_t i = 0; i < nx; i++) {
        if (!isfinite(x[i])) {
            logError(comp, "%s: state %zu (\"%s\") = %g is not a finite number.", function, i + 1,
                     MODEL_VARIABLES[modelStateValueReference(i)].name, x[i]);
            return Error;
        }
    }
    modelSetContinuousStates(comp, x);
    comp->s.valuesValid = false;
    return OK;
}

Status getDerivativesChecked(ModelInstance *comp, const char *function, double dx[], size_t nx) {
    if (checkVector(comp, function, MASK_GetDerivatives, dx, nx, "derivatives requested") > Warning) return Error;
    return modelGetDerivatives(comp, dx);
}

Status getNominalsChecked(ModelInstance *comp, const char *function, double nominals[], size_t nx) {
    if (checkVector(comp, function, MASK_GetNominalsOfContinuousStates, nominals, nx, "nominals requested") > Warning)
        return Error;
    for (size_t i = 0; i < nx; i++) nominals[i] = modelStateNominal(i);
    return OK;
}

Status setTimeChecked(ModelInstance *comp, const char *function, double time) {
    if (checkState(comp, function, MASK_SetTime) > Warning) return Error;
    if (!isfinite(time)) {
        logError(comp, "%s: time %g is not a finite number.", function, time);
        return Error;
    }
    comp->s.time = time;
    comp->s.valuesValid = false;
    return OK;
}

#else /* Co-Simulation only: every Model Exchange function is refused */

static Status noModelExchange(const ModelInstance *comp, const char *function) {
    logError(comp, "%s: this FMU has no Model Exchange interface (Co-Simulation only).", function);
    return Error;
}

Status getContinuousStatesChecked(ModelInstance *comp, const char *function, double x[], size_t nx) {
    (void)x;
    (void)nx;
    return noModelExchange(comp, function);
}

Status setContinuousStatesChecked(ModelInstance *comp, const char *function, const double x[], size_t nx) {
    (void)x;
    (void)nx;
    return noModelExchange(comp, function);
}

Status getDerivativesChecked(ModelInstance *comp, const char *function, double dx[], size_t nx) {
    (void)dx;
    (void)nx;
    return noModelExchange(comp, function);
}

Status getNominalsChecked(ModelInstance *comp, const char *function, double nominals[], size_t nx) {
    (void)nominals;
    (void)nx;
    return noModelExchange(comp, function);
}

Status setTimeChecked(ModelInstance *comp, const char *function, double time) {
    (void)time;
    return noModelExchange(comp, function);
}

#endif

/* event mode (the front ends allow it in Model Exchange only) */
void eventUpdate(ModelInstance *comp, bool *nextEventTimeDefined, double *nextEventTime) {
#if MODEL_TIME_EVENTS
    modelUpdateDiscreteStates(comp);
    comp->s.valuesValid = false;
    const double next = modelNextEventTime(comp, comp->s.time);
#else
    (void)comp;
    const double next = INFINITY;
#endif
    *nextEventTimeDefined = isfinite(next);
    *nextEventTime = isfinite(next) ? next : 0.0;
}
