/*
 * cosimulation.c: Co-Simulation (generic). doStep checks a communication
 * step [t, t + H] against the instance's time and then either lets the model
 * do it (MODEL_DISCRETE_STEP: modelDoStep, e.g. a sampled controller) or
 * integrates the model's Model Exchange callbacks with the method of
 * modelSolverSettings():
 *
 * - SolverRK4: classic fourth-order Runge-Kutta substeps of h; when H is not
 *   a multiple of it the last substep is shorter. Substep times are t + k*h
 *   (multiplied, not accumulated), the end time is exactly t + H.
 * - SolverBS32, SolverRK43, SolverDP54: an embedded Runge-Kutta pair
 *   (Bogacki-Shampine 3(2); classic RK4 with the third-order solution
 *   (k1 + 2 k2 + 2 k3 + k5) / 6, k5 the derivative at the new point, so the
 *   estimate is h (k4 - k5) / 6; Dormand-Prince 5(4)) with error control: a step is accepted when
 *   max_i |err_i| / (atol nominal_i + rtol max(|x_i|, |x_new_i|)) <= 1 (the
 *   higher-order solution is kept), and the next step size is
 *   h (0.9 / norm)^(1/(q+1)), q the estimate's order, within [0.2, 5] h (at
 *   most h after a rejection). The inputs jump at communication points, so no
 *   step crosses one: the last step ends on t + H and the next communication
 *   step starts with a fresh first stage (the FSAL stage is reused only
 *   inside a communication step). The step size the controller proposed
 *   carries over (comp->s.solver, part of the FMU state): a step shortened
 *   to end on t + H or at an event does not shrink it. The first attempt of
 *   a run is the whole communication step.
 *
 * With MODEL_TIME_EVENTS a step with an event time strictly inside ends there
 * (for RK4: the substep is done as two RK4 steps and the substep grid stays
 * t + k*h), and the model's discrete variables are updated at the end of every
 * accepted step.
 */
#include <float.h>
#include <math.h>
#include <string.h>

#include "guard.h"
#include "model.h"

/* relative tolerance on the communication point against the FMU's own time */
#define TIME_TOLERANCE 1e-9

#if !MODEL_DISCRETE_STEP
/* a step longer than this many substeps (or adaptive step attempts) is refused rather than run for
 * long: 1e6 substeps are ~20 s of the plant's RK4 (4 evaluations of ~4 us each); a doStep of
 * H = 1e6 s in 1 ms substeps (1e9) used to run for hours */
#define MAX_SUBSTEPS 1.0e6

static Status derivativesAt(ModelInstance *comp, double t, const double x[], double dx[]) {
    comp->s.time = t;
    modelSetContinuousStates(comp, x);
    comp->s.valuesValid = false;
    comp->s.solver.evaluations += 1.0;
    return modelGetDerivatives(comp, dx);
}

/* An accepted step to t1 with the new states x: non-finite states fail; the model projects them and
 * updates its discrete variables; x becomes the projected states. */
static Status acceptStep(ModelInstance *comp, const char *function, double t1, double x[]) {
    for (size_t j = 0; j < NX; j++) {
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
    comp->s.solver.steps += 1.0;
    return OK;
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
    for (size_t j = 0; j < NX; j++) x[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    return acceptStep(comp, function, t1, x);
}

/* The end of a step from t0 towards t1: the next event time if one lies strictly inside. */
static double stepEnd(const ModelInstance *comp, double t0, double t1) {
#if MODEL_TIME_EVENTS
    const double event = modelNextEventTime(comp, t0);
    if (event < t1) return event;
#else
    (void)comp;
    (void)t0;
#endif
    return t1;
}

/* Whether the model's discrete variables change in (t0, t1]. */
static bool eventUpTo(const ModelInstance *comp, double t0, double t1) {
#if MODEL_TIME_EVENTS
    return modelNextEventTime(comp, t0) <= t1;
#else
    (void)comp;
    (void)t0;
    (void)t1;
    return false;
#endif
}

/* [t, t + H] in RK4 substeps of h; leaves the instance at the end time. */
static Status integrateRK4(ModelInstance *comp, const char *function, double t, double H, double h) {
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
            const double tb = stepEnd(comp, t0, t1);
            const Status status = rk4Step(comp, function, t0, tb, x);
            if (status > Warning) return status;
            t0 = tb;
        } while (t0 < t1);
    }
    return OK;
}

/* An explicit embedded Runge-Kutta pair: a[i][j] (j < i), the solution's weights b (order p) and
 * e = b - bhat, the difference to the embedded solution of order q; fsal: the last stage is the
 * derivative at the new solution. */
#define MAX_STAGES 7
typedef struct {
    const char *name;
    int stages, q;
    bool fsal;
    double c[MAX_STAGES], a[MAX_STAGES][MAX_STAGES], b[MAX_STAGES], e[MAX_STAGES];
} Tableau;

static const Tableau BS32 = {
    "Bogacki-Shampine 3(2)", 4, 2, true,
    {0.0, 1.0 / 2.0, 3.0 / 4.0, 1.0},
    {{0.0}, {1.0 / 2.0}, {0.0, 3.0 / 4.0}, {2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0}},
    {2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0},
    {2.0 / 9.0 - 7.0 / 24.0, 1.0 / 3.0 - 1.0 / 4.0, 4.0 / 9.0 - 1.0 / 3.0, -1.0 / 8.0},
};

static const Tableau RK43 = {
    "RK4(3)", 5, 3, true,
    {0.0, 1.0 / 2.0, 1.0 / 2.0, 1.0, 1.0},
    {{0.0}, {1.0 / 2.0}, {0.0, 1.0 / 2.0}, {0.0, 0.0, 1.0}, {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0}},
    {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0, 0.0},
    {0.0, 0.0, 0.0, 1.0 / 6.0, -1.0 / 6.0},
};

static const Tableau DP54 = {
    "Dormand-Prince 5(4)", 7, 4, true,
    {0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0},
    {{0.0},
     {1.0 / 5.0},
     {3.0 / 40.0, 9.0 / 40.0},
     {44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0},
     {19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0},
     {9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0},
     {35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0}},
    {35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0},
    {71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0},
};

#define SAFETY 0.9
#define FAC_MIN 0.2
#define FAC_MAX 5.0

/* [t, t + H] with the error-controlled pair; leaves the instance at the end time. */
static Status integrateAdaptive(ModelInstance *comp, const char *function, double t, double H,
                                const Tableau *tab, double rtol, double atol) {
    if (!(rtol > 0.0) || !(atol > 0.0) || !isfinite(rtol) || !isfinite(atol)) {
        logError(comp, "%s: solver tolerances rtol = %g, atol = %g must be > 0.", function, rtol, atol);
        return Error;
    }
    const double tEnd = t + H;
    const double exponent = 1.0 / (tab->q + 1.0);
    double x[NX], xs[NX], k[MAX_STAGES][NX];
    modelGetContinuousStates(comp, x);
    double h = comp->s.solver.h > 0.0 ? comp->s.solver.h : H;
    bool haveFirst = false; /* k[0] is the derivative at (t0, x) with this communication step's inputs */
    bool rejected = false;  /* the last attempt from t0 was rejected */
    double t0 = t;
    double attempts = 0.0;
    while (t0 < tEnd) {
        /* the step ends on the communication point if it would pass it or stop just short of it */
        double t1 = t0 + h >= tEnd - 1e-3 * h ? tEnd : t0 + h;
        t1 = stepEnd(comp, t0, t1);
        const bool shortened = t1 < t0 + h;
        const double dt = t1 - t0;
        /* the controller's step size must stay above round-off (a piece up to an event or the end may not) */
        if (!(h > 16.0 * DBL_EPSILON * fmax(1.0, fabs(t0))) || (attempts += 1.0) > MAX_SUBSTEPS) {
            logError(comp, "%s: %s cannot meet rtol = %g, atol = %g at t = %.9g s (step size %g after %.0f steps).",
                     function, tab->name, rtol, atol, t0, h, attempts);
            return Error;
        }
        Status status;
        if (!haveFirst && (status = derivativesAt(comp, t0, x, k[0])) > Warning) return status;
        haveFirst = true;
        for (int i = 1; i < tab->stages; i++) {
            for (size_t j = 0; j < NX; j++) {
                double sum = 0.0;
                for (int m = 0; m < i; m++) sum += tab->a[i][m] * k[m][j];
                xs[j] = x[j] + dt * sum;
            }
            if ((status = derivativesAt(comp, t0 + tab->c[i] * dt, xs, k[i])) > Warning) return status;
        }
        double xn[NX], norm = 0.0;
        for (size_t j = 0; j < NX; j++) {
            double sum = 0.0, err = 0.0;
            for (int m = 0; m < tab->stages; m++) {
                sum += tab->b[m] * k[m][j];
                err += tab->e[m] * k[m][j];
            }
            xn[j] = x[j] + dt * sum;
            const double scale = atol * modelStateNominal(j) + rtol * fmax(fabs(x[j]), fabs(xn[j]));
            const double r = fabs(dt * err) / scale;
            norm = r > norm || isnan(r) ? r : norm; /* a NaN fails the test below */
        }
        double fac = norm > 0.0 ? SAFETY * pow(norm, -exponent) : FAC_MAX;
        fac = fac < FAC_MIN ? FAC_MIN : (fac > FAC_MAX ? FAC_MAX : fac);
        if (!(norm <= 1.0)) { /* rejected (or not finite): again from t0 with a shorter step */
            comp->s.solver.rejected += 1.0;
            h = dt * (isnan(norm) ? FAC_MIN : fac);
            rejected = true;
            continue;
        }
        if (rejected && fac > 1.0) fac = 1.0;
        const double proposed = dt * fac;
        h = shortened && proposed < h ? h : proposed; /* a step cut short does not shrink the step size */
        if ((status = acceptStep(comp, function, t1, xn)) > Warning) return status;
        memcpy(x, xn, sizeof(x));
        /* the FSAL stage is the derivative at the new point, unless the discrete variables changed there
         * (an event); the projection of acceptStep changes the states by round-off only */
        haveFirst = tab->fsal && t1 < tEnd && !eventUpTo(comp, t0, t1);
        if (haveFirst) memcpy(k[0], k[tab->stages - 1], sizeof(k[0]));
        rejected = false;
        t0 = t1;
    }
    comp->s.solver.h = h;
    return OK;
}

/* [t, t + H] with the model's method; leaves the instance at the end time. */
static Status integrate(ModelInstance *comp, const char *function, double t, double H) {
    SolverSettings settings;
    modelSolverSettings(comp, &settings);
    switch (settings.method) {
        case SolverRK4: return integrateRK4(comp, function, t, H, settings.h);
        case SolverBS32: return integrateAdaptive(comp, function, t, H, &BS32, settings.rtol, settings.atol);
        case SolverRK43: return integrateAdaptive(comp, function, t, H, &RK43, settings.rtol, settings.atol);
        case SolverDP54: return integrateAdaptive(comp, function, t, H, &DP54, settings.rtol, settings.atol);
    }
    logError(comp, "%s: unknown solver method %d.", function, settings.method);
    return Error;
}
#endif

Status doStep(ModelInstance *comp, const char *function, double currentCommunicationPoint,
              double communicationStepSize) {
    if (checkState(comp, function, MASK_DoStep) > Warning) return Error;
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
    /* the step's held outputs: one that is not finite fails the step (the time stays at t) */
    if (status <= Warning && checkOutputsFinite(comp, function) > Warning) return Error;
#else
    Status status = integrate(comp, function, t, H);
#endif
    if (status > Warning) return status;
    comp->s.time = t + H;
    comp->s.valuesValid = false;
    return status;
}
