/*
 * A minimal FMI 2.0 importer of the CombinedSystem plant FMU, for valgrind:
 * dlopens the binary and runs, twice, a Co-Simulation instance through
 * instantiate / initialise / N steps (inputs set and outputs read at every
 * step, FMU state got, serialized, restored and freed, one rejected NaN
 * input, reaction wheel 1 failing inside a step) / terminate / free, and a
 * Model Exchange instance through a few derivative evaluations of its NX continuous states (the
 * modelDescription's count: FMI 2 has no call that gives it).
 *
 * usage: plant_fmu_driver BINARY GUID VR_THRUST1 VR_QDD1 VR_BASE_R1 VR_SOLVER_H STEPS VR_FAIL_TIME1 NX
 * exit status 0 when every call behaved as expected.
 */
#include <math.h>

#include "fmi2_host.h"

int main(int argc, char **argv) {
    if (argc != 10 || atoi(argv[9]) < 1) {
        fprintf(stderr, "usage: %s BINARY GUID VR_THRUST1 VR_QDD1 VR_BASE_R1 VR_SOLVER_H STEPS VR_FAIL_TIME1 NX\n",
                argv[0]);
        return 2;
    }
    const fmi2ValueReference vr_thrust = (fmi2ValueReference)atoi(argv[3]);
    const fmi2ValueReference vr_qdd = (fmi2ValueReference)atoi(argv[4]);
    const fmi2ValueReference vr_r = (fmi2ValueReference)atoi(argv[5]);
    const fmi2ValueReference vr_h = (fmi2ValueReference)atoi(argv[6]);
    const int steps = atoi(argv[7]);
    const fmi2ValueReference vr_fail = (fmi2ValueReference)atoi(argv[8]);
    const size_t nx = (size_t)atoi(argv[9]);
    void *lib = open_binary(argv[1], 2);
    FMI2_COSIMULATION(LOAD_FMI2)
    FMI2_FMU_STATE(LOAD_FMI2)
    LOAD_FMI2(NewDiscreteStates)
    LOAD_FMI2(EnterContinuousTimeMode)
    LOAD_FMI2(SetTime)
    LOAD_FMI2(GetContinuousStates)
    LOAD_FMI2(SetContinuousStates)
    LOAD_FMI2(GetDerivatives)

    const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    for (int loop = 0; loop < 2; loop++) {
        fmi2Component c = fmi2Instantiate("cs", fmi2CoSimulation, argv[2], "", &callbacks, fmi2False, fmi2False);
        if (!c) return 1;
        const double h = 1e-3, fail = (0.25 * steps + 0.37) * h; /* inside a substep: it is split there */
        CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(fmi2EnterInitializationMode(c));
        CHECK(fmi2SetReal(c, &vr_h, 1, &h));
        CHECK(fmi2SetReal(c, &vr_fail, 1, &fail));
        CHECK(fmi2ExitInitializationMode(c));
        double t = 0.0, r[3];
        const fmi2ValueReference vr_rs[3] = {vr_r, vr_r + 1, vr_r + 2};
        for (int n = 0; n < steps; n++) {
            const double thrust = 1.0 + sin(t), qdd = 0.01 * cos(t);
            CHECK(fmi2SetReal(c, &vr_thrust, 1, &thrust));
            CHECK(fmi2SetReal(c, &vr_qdd, 1, &qdd));
            CHECK(fmi2DoStep(c, t, h, fmi2True));
            t = (n + 1) * h;
            CHECK(fmi2GetReal(c, vr_rs, 3, r));
            if (n == steps / 2) {
                STATE_ROUND_TRIP(c, 0);
                const double bad = NAN;
                if (fmi2SetReal(c, &vr_thrust, 1, &bad) != fmi2Error) return 1;
            }
        }
        if (!(fabs(r[0]) > 0.0) || !isfinite(r[0])) return 1;
        CHECK(fmi2Terminate(c));
        fmi2FreeInstance(c);

        fmi2Component m = fmi2Instantiate("me", fmi2ModelExchange, argv[2], "", &callbacks, fmi2False, fmi2False);
        if (!m) return 1;
        fmi2EventInfo info;
        double *x = calloc(nx, sizeof(double)), *dx = calloc(nx, sizeof(double));
        if (!x || !dx) return 1;
        CHECK(fmi2SetupExperiment(m, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(fmi2EnterInitializationMode(m));
        CHECK(fmi2ExitInitializationMode(m));
        CHECK(fmi2NewDiscreteStates(m, &info));
        CHECK(fmi2EnterContinuousTimeMode(m));
        CHECK(fmi2GetContinuousStates(m, x, nx));
        for (int k = 0; k < 10; k++) {
            CHECK(fmi2SetTime(m, 0.01 * k));
            CHECK(fmi2SetContinuousStates(m, x, nx));
            CHECK(fmi2GetDerivatives(m, dx, nx));
            for (size_t i = 0; i < nx; i++) x[i] += 0.01 * dx[i];
        }
        CHECK(fmi2Terminate(m));
        fmi2FreeInstance(m);
        free(x);
        free(dx);
    }
    dlclose(lib);
    return 0;
}
