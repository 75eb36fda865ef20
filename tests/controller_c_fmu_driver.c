/*
 * A minimal FMI 2.0 importer of the native BaseControllerC FMU, for valgrind:
 * dlopens the binary and runs, twice, one Co-Simulation instance through
 *   instantiate / a rejected initialisation (method = 7) that is corrected /
 *   STEPS steps (inputs set, outputs read; at the middle an FMU state got,
 *   serialized, deserialized, set and freed, and one rejected NaN input) /
 *   reset / a second initialisation with the sensor on (noise and delay; if it has one) and
 *   STEPS / 10 steps / terminate / free.
 * Any controller FMU with a method parameter (7 refused, 1 valid), 12 contiguous base-state inputs and
 * NT contiguous thrust outputs (default 12) runs: a tree controller (issue 16) has no sensor, so
 * VR_DELAY and VR_R_STD1 may be "-" (the second initialisation is then the first one again).
 *
 * usage: controller_c_fmu_driver BINARY GUID VR_METHOD VR_DELAY VR_R_STD1 VR_BASE_R1 VR_THRUST1 STEPS [NT]
 * exit status 0 when every call behaved as expected.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_host.h"

int main(int argc, char **argv) {
    const int nt = argc == 10 ? atoi(argv[9]) : 12;
    if ((argc != 9 && argc != 10) || nt < 1 || nt > 12) {
        fprintf(stderr, "usage: %s BINARY GUID VR_METHOD VR_DELAY VR_R_STD1 VR_BASE_R1 VR_THRUST1 STEPS [NT <= 12]\n",
                argv[0]);
        return 2;
    }
    const int sensor = strcmp(argv[4], "-") != 0 && strcmp(argv[5], "-") != 0;
    const fmi2ValueReference vr_method = (fmi2ValueReference)atoi(argv[3]);
    const fmi2ValueReference vr_delay = sensor ? (fmi2ValueReference)atoi(argv[4]) : 0;
    const fmi2ValueReference vr_std = sensor ? (fmi2ValueReference)atoi(argv[5]) : 0;
    const fmi2ValueReference vr_r = (fmi2ValueReference)atoi(argv[6]);
    const fmi2ValueReference vr_thrust = (fmi2ValueReference)atoi(argv[7]);
    const int steps = atoi(argv[8]);
    void *lib = open_binary(argv[1], 2);
    FMI2_COSIMULATION(LOAD_FMI2)
    FMI2_FMU_STATE(LOAD_FMI2)
    LOAD_FMI2(Reset)
    LOAD_FMI2(SetInteger)

    const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    const fmi2ValueReference vr_x[12] = {vr_r,     vr_r + 1, vr_r + 2, vr_r + 3, vr_r + 4,  vr_r + 5,
                                         vr_r + 6, vr_r + 7, vr_r + 8, vr_r + 9, vr_r + 10, vr_r + 11};
    const fmi2ValueReference vr_f[12] = {vr_thrust,     vr_thrust + 1, vr_thrust + 2, vr_thrust + 3,
                                         vr_thrust + 4, vr_thrust + 5, vr_thrust + 6, vr_thrust + 7,
                                         vr_thrust + 8, vr_thrust + 9, vr_thrust + 10, vr_thrust + 11};
    const double h = 0.01;
    for (int loop = 0; loop < 2; loop++) {
        fmi2Component c = fmi2Instantiate("controller", fmi2CoSimulation, argv[2], "", &callbacks, fmi2False,
                                          fmi2False);
        if (!c) return 1;
        CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(fmi2EnterInitializationMode(c));
        const fmi2Integer bad = 7, good = 1;
        CHECK(fmi2SetInteger(c, &vr_method, 1, &bad));
        if (fmi2ExitInitializationMode(c) != fmi2Error) return 1;   /* method = 7 is refused ... */
        CHECK(fmi2SetInteger(c, &vr_method, 1, &good));               /* ... and can be corrected */
        CHECK(fmi2ExitInitializationMode(c));
        double t = 0.0, x[12], thrust[12];
        for (int n = 0; n < steps; n++) {
            for (int j = 0; j < 12; j++) x[j] = 1e-4 * sin(t + j);
            CHECK(fmi2SetReal(c, vr_x, 12, x));
            CHECK(fmi2DoStep(c, t, h, fmi2True));
            t = (n + 1) * h;
            CHECK(fmi2GetReal(c, vr_f, (size_t)nt, thrust));
            for (int j = 0; j < nt; j++)
                if (!isfinite(thrust[j]) || thrust[j] < 0.0) return 1;
            if (n == steps / 2) {
                STATE_ROUND_TRIP(c, 1);                                /* deserialized into the existing state too */
                const double nan_input = NAN;
                if (fmi2SetReal(c, vr_x, 1, &nan_input) != fmi2Error) return 1;
            }
        }
        /* again from the start, with a noisy and delayed measurement */
        CHECK(fmi2Reset(c));
        CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        if (sensor) {
            const fmi2Integer delay = 3;
            const double std[3] = {1e-5, 2e-5, 3e-5};
            const fmi2ValueReference vr_stds[3] = {vr_std, vr_std + 1, vr_std + 2};
            CHECK(fmi2SetInteger(c, &vr_delay, 1, &delay));
            CHECK(fmi2SetReal(c, vr_stds, 3, std));
        }
        CHECK(fmi2EnterInitializationMode(c));
        CHECK(fmi2ExitInitializationMode(c));
        t = 0.0;
        for (int n = 0; n < steps / 10; n++) {
            CHECK(fmi2DoStep(c, t, h, fmi2True));
            t = (n + 1) * h;
            CHECK(fmi2GetReal(c, vr_f, (size_t)nt, thrust));
        }
        CHECK(fmi2Terminate(c));
        fmi2FreeInstance(c);
    }
    dlclose(lib);
    return 0;
}
