/* A minimal base controller for the transposition study in plain C: FMI 2.0 Co-Simulation, one file.
 *
 * The same law as docs/examples/python_controller/PDController.py: a PD on the base pose (inertial
 * axes, normalised gains Kp = m kp_bar, Kd = m kd_bar; J kp_bar, J kd_bar for the attitude), the force
 * to the thruster pairs 1&4, 5&8, 9&12 in base axes, the torque (less the pairs' torque) to wheels
 * 1..3; a wheel the plant reports failed (wheel.ok[k] = 0) gets no torque. The arms are held at
 * the initial pose of the reference model. Build it with build.sh (gcc and the FMI 2 headers that
 * fmpy ships); the value references below are those of modelDescription.xml.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define GUID "{5b1d2c0e-8f3a-4c47-9d61-0a7e2f4b9c13}"

/* value references: parameters, inputs, outputs (modelDescription.xml) */
enum {
    KP_P, KD_P, KP_O, KD_O, R_DES, E_DES = R_DES + 3, MASS = E_DES + 3, J_B, FMAX = J_B + 3, QA0, QB0 = QA0 + 7,
    IN_R = QB0 + 10, IN_E = IN_R + 3, IN_V = IN_E + 3, IN_W = IN_V + 3, IN_OK = IN_W + 3,
    OUT_F = IN_OK + 4, OUT_TAU = OUT_F + 12, OUT_QA = OUT_TAU + 4, OUT_QDA = OUT_QA + 7, OUT_QDDA = OUT_QDA + 7,
    OUT_QB = OUT_QDDA + 7, OUT_QDB = OUT_QB + 10, OUT_QDDB = OUT_QDB + 10, N_VARS = OUT_QDDB + 10
};
#define N_PARAMETERS IN_R

#define DEG (3.14159265358979323846 / 180.0)
/* the parameters' start values (the same numbers as modelDescription.xml): gains of the reference
   model's controller, its base mass and principal inertia, 5 N thrusters, initial joint angles */
static const double START[N_PARAMETERS] = {
    1.69, 2.6, 0.64, 4.8, 0, 0, 0, 0, 0, 0, 2000.0, 1210.0, 1190.0, 1080.0, 5.0,
    2.244117 * DEG, 42.050225 * DEG, -6.537731 * DEG, -106.691727 * DEG, -4.830481 * DEG, 64.905741 * DEG,
    4.672625 * DEG,
    2.216438 * DEG, 8.589927 * DEG, -6.623945 * DEG, 1.995486 * DEG, -10.544193 * DEG, -5.587144 * DEG,
    -4.860519 * DEG, -7.809072 * DEG, 5.337936 * DEG, -3.976139 * DEG};
#define PAIR_LEVER 0.6   /* m: each firing pair's torque about the base CoM per newton */

typedef struct {
    double v[N_VARS];
    double time;
    fmi2CallbackFunctions cb;
    char name[64];
} Instance;

static void logf_(Instance *c, fmi2Status s, const char *fmt, ...) {
    char msg[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, s, s == fmi2OK ? "logAll" : "logStatusError",
                                   "%s", msg);
}

static void reset_values(Instance *c) {
    memset(c->v, 0, sizeof c->v);
    memcpy(c->v, START, sizeof START);
    for (int k = 0; k < 4; k++) c->v[IN_OK + k] = 1.0;
    c->time = 0.0;
}

/* R = Rx(a) Ry(b) Rz(c), base -> inertial; out = R^T x */
static void to_base(const double e[3], const double x[3], double out[3]) {
    double ca = cos(e[0]), sa = sin(e[0]), cb = cos(e[1]), sb = sin(e[1]), cc = cos(e[2]), sc = sin(e[2]);
    double R[3][3] = {{cb * cc, -cb * sc, sb},
                      {ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb},
                      {sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb}};
    for (int i = 0; i < 3; i++) out[i] = R[0][i] * x[0] + R[1][i] * x[1] + R[2][i] * x[2];
}

static void control(Instance *c) {
    double *v = c->v, force[3], torque[3], f0[3], t0[3], pair[3];
    for (int i = 0; i < 3; i++) {
        force[i] = -v[MASS] * (v[KP_P] * (v[IN_R + i] - v[R_DES + i]) + v[KD_P] * v[IN_V + i]);
        torque[i] = -v[J_B + i] * (v[KP_O] * (v[IN_E + i] - v[E_DES + i]) + v[KD_O] * v[IN_W + i]);
    }
    to_base(&v[IN_E], force, f0);
    to_base(&v[IN_E], torque, t0);
    static const int pos[3] = {0, 4, 8}, neg[3] = {3, 7, 11};       /* thrusters 1&4, 5&8, 9&12 */
    for (int i = 0; i < 12; i++) v[OUT_F + i] = 0.0;
    for (int a = 0; a < 3; a++) {
        double f = fabs(f0[a]) < v[FMAX] ? fabs(f0[a]) : v[FMAX];
        v[OUT_F + (f0[a] >= 0.0 ? pos[a] : neg[a])] = f;
    }
    pair[0] = v[OUT_F + 8] + v[OUT_F + 11];     /* about x0 */
    pair[1] = v[OUT_F + 0] + v[OUT_F + 3];      /* about y0 */
    pair[2] = v[OUT_F + 4] + v[OUT_F + 7];      /* about z0 */
    for (int k = 0; k < 3; k++)                 /* the base receives -tau_k a_k */
        v[OUT_TAU + k] = v[IN_OK + k] > 0.5 ? -(t0[k] - PAIR_LEVER * pair[k]) : 0.0;
    v[OUT_TAU + 3] = 0.0;
    for (int j = 0; j < 7; j++) v[OUT_QA + j] = v[QA0 + j];
    for (int j = 0; j < 10; j++) v[OUT_QB + j] = v[QB0 + j];
}

/* ---- FMI 2.0 ------------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)location; (void)visible; (void)loggingOn;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, GUID) != 0) return NULL;
    Instance *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    if (cb) c->cb = *cb;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "controller");
    reset_values(c);
    return c;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)c; (void)on; (void)n; (void)cats; return fmi2OK;
}
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    ((Instance *)c)->time = t0;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { control(c); return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { reset_values(c); return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Instance *inst = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_VARS) { logf_(inst, fmi2Error, "no Real variable %u", vr[i]); return fmi2Error; }
        value[i] = inst->v[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Instance *inst = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= OUT_F) { logf_(inst, fmi2Error, "variable %u cannot be set", vr[i]); return fmi2Error; }
        if (!isfinite(value[i])) { logf_(inst, fmi2Error, "variable %u: %g is not finite", vr[i], value[i]); return fmi2Error; }
        inst->v[vr[i]] = value[i];
    }
    return fmi2OK;
}

static fmi2Status none(fmi2Component c, const char *what) {
    logf_(c, fmi2Error, "%s: this FMU has no such variables or capability", what);
    return fmi2Error;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    (void)vr; (void)v; return n ? none(c, "fmi2GetInteger") : fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)vr; (void)v; return n ? none(c, "fmi2GetBoolean") : fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)vr; (void)v; return n ? none(c, "fmi2GetString") : fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    (void)vr; (void)v; return n ? none(c, "fmi2SetInteger") : fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)vr; (void)v; return n ? none(c, "fmi2SetBoolean") : fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)vr; (void)v; return n ? none(c, "fmi2SetString") : fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    Instance *inst = c;
    (void)no_prior;
    if (!(h > 0.0)) { logf_(inst, fmi2Error, "step size %g is not > 0", h); return fmi2Error; }
    control(inst);                 /* from the inputs at t, held over the step */
    inst->time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return none(c, "fmi2CancelStep"); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) {
    (void)k; (void)v; return none(c, "fmi2GetStatus");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    Instance *inst = c;
    if (k == fmi2LastSuccessfulTime) { *v = inst->time; return fmi2OK; }
    return none(c, "fmi2GetRealStatus");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) {
    (void)k; (void)v; return none(c, "fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    (void)k; (void)v; return none(c, "fmi2GetBooleanStatus");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) {
    (void)k; (void)v; return none(c, "fmi2GetStringStatus");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    (void)vr; (void)n; (void)order; (void)v; return none(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) {
    (void)vr; (void)n; (void)order; (void)v; return none(c, "fmi2GetRealOutputDerivatives");
}
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return none(c, "fmi2GetFMUstate"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; return none(c, "fmi2SetFMUstate"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return none(c, "fmi2FreeFMUstate"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)s; (void)n; return none(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s; (void)b; (void)n; return none(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    (void)b; (void)n; (void)s; return none(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real df[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)df; return none(c, "fmi2GetDirectionalDerivative");
}
