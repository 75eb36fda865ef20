/*
 * cosimulation.c: Co-Simulation (generic). doStep checks a communication
 * step [t, t + H] against the instance's time and then either lets the model
 * do it (MODEL_DISCRETE_STEP: modelDoStep, e.g. a sampled controller) or
 * integrates the model's Model Exchange callbacks with classic fourth-order
 * Runge-Kutta substeps of modelSolverStepSize(); when H is not a multiple of
 * it the last substep is shorter. Substep times are t + k*h (multiplied, not
 * accumulated), the end time is exactly t + H. With MODEL_TIME_EVENTS a
 * substep with an event time strictly inside is done as two RK4 steps, up to
 * the event and on from it (the substep grid stays t + k*h), and the model's
 * discrete variables are updated at the end of every substep.
 */
#include <math.h>
#include <string.h>

#include "model.h"

/* relative tolerance on the communication point against the FMU's own time */
#define TIME_TOLERANCE 1e-9

#if !MODEL_DISCRETE_STEP
/* a step longer than this many substeps is refused rather than run for hours */
#define MAX_SUBSTEPS 1.0e9

static Status derivativesAt(ModelInstance *comp, double t, const double x[], double dx[]) {
    comp->s.time = t;
    modelSetContinuousStates(comp, x);
    comp->s.valuesValid = false;
    return modelGetDerivatives(comp, dx);
}

/* One classic RK4 step of x from t0 to t1; leaves the instance at t1 with the new (projected) states. */
static Status rk4Step(ModelInstance *comp, const char *function, double t0, double t1, double x[]) {
    double xs[NX], k1[NX], k2[NX], k3[NX], k4[NX]; /* NX > 0 here (model.h) */
    const double dt = t1 - t0;
    Status status = derivativesAt(comp, t0, x, k1);
    if (status > Warning) return status;
    for (size_t j = 0; j < NX; j++) xs[j] = x[j] + 0.5 * dt * k1[j];
    if ((status = derivativesAt(comp, t0 + 0.5 * dt, xs, k2)) > Warning) return status;
    for (size_t j = 0; j < NX; j++) xs[j] = x[j] + 0.5 * dt * k2[j];
    if ((status = derivativesAt(comp, t0 + 0.5 * dt, xs, k3)) > Warning) return status;
    for (size_t j = 0; j < NX; j++) xs[j] = x[j] + dt * k3[j];
    if ((status = derivativesAt(comp, t1, xs, k4)) > Warning) return status;
    for (size_t j = 0; j < NX; j++) {
        x[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        if (!isfinite(x[j])) {
            logError(comp, "%s: state \"%s\" became %g at t = %.9g s: the integration failed.", function,
                     MODEL_VARIABLES[modelStateValueReference(j)].name, x[j], t1);
            return Error;
        }
    }
    comp->s.time = t1;
    modelSetContinuousStates(comp, x);
    modelAfterSubstep(comp);
#if MODEL_TIME_EVENTS
    modelUpdateDiscreteStates(comp);
#endif
    modelGetContinuousStates(comp, x); /* after the projection */
    return OK;
}

/* [t, t + H] in RK4 substeps; leaves the instance at the end time. */
static Status integrate(ModelInstance *comp, const char *function, double t, double H) {
    const double h = modelSolverStepSize(comp);
    if (!isfinite(h) || !(h > 0.0)) {
        logError(comp, "%s: internal solver step %g must be > 0.", function, h);
        return Error;
    }
    const double ratio = H / h;
    if (ratio > MAX_SUBSTEPS) {
        logError(comp, "%s: communicationStepSize = %g needs %.3g solver substeps of %g s (limit %.0g).", function,
                 H, ratio, h, MAX_SUBSTEPS);
        return Error;
    }
    /* the tolerance keeps H = 10 h from becoming 11 substeps through rounding of H / h */
    size_t n = (size_t)ceil(ratio - 1e-9);
    if (n == 0) n = 1;
    const double tEnd = t + H;

    double x[NX];
    modelGetContinuousStates(comp, x);
    for (size_t i = 0; i < n; i++) {
        const double t1 = (i + 1 == n) ? tEnd : t + (double)(i + 1) * h;
        double t0 = t + (double)i * h;
        do { /* once, or in pieces that end at the event times inside the substep */
            double tb = t1;
#if MODEL_TIME_EVENTS
            const double event = modelNextEventTime(comp, t0);
            if (event < tb) tb = event;
#endif
            const Status status = rk4Step(comp, function, t0, tb, x);
            if (status > Warning) return status;
            t0 = tb;
        } while (t0 < t1);
    }
    return OK;
}
#endif

Status doStep(ModelInstance *comp, const char *function, double currentCommunicationPoint,
              double communicationStepSize) {
    if (checkState(comp, function, StepMode) > Warning) return Error;
    const double t = currentCommunicationPoint;
    const double H = communicationStepSize;
    if (!isfinite(H) || !(H > 0.0)) {
        logError(comp, "%s: communicationStepSize = %g must be a finite number > 0.", function, H);
        return Error;
    }
    if (!isfinite(t) || fabs(t - comp->s.time) > TIME_TOLERANCE * fmax(1.0, fabs(comp->s.time))) {
        logError(comp,
                 "%s: currentCommunicationPoint = %.17g does not match the FMU's time %.17g "
                 "(steps must follow each other without gaps).",
                 function, t, comp->s.time);
        return Error;
    }
#if MODEL_DISCRETE_STEP
    Status status = modelDoStep(comp, t, H);
#else
    Status status = integrate(comp, function, t, H);
#endif
    if (status > Warning) return status;
    comp->s.time = t + H;
    comp->s.valuesValid = false;
    return status;
}
