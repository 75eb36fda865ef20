/*
 * A minimal native (non-Python) FMI 2.0 importer of the BaseController FMU:
 * dlopens the binary, instantiates, initialises, runs N communication steps
 * of 10 ms with the base at rest and prints, after the last step, the values
 * of the requested output value references, one per line ("%.17g").
 *
 * The pythonfmu binary is not linked against libpython: run it with
 * LD_PRELOAD=<libpython3.x.so> (and PYTHONPATH pointing at numpy and scipy).
 *
 * usage: controller_fmu_native BINARY RESOURCES_URI GUID STEPS VR...
 * exit status 0 when every call returned fmi2OK, 3 when the binary does not load; it ends by
 * returning from main (a normal exit()).
 */
#include "fmi2_host.h"

int main(int argc, char **argv) {
    if (argc < 6) {
        fprintf(stderr, "usage: %s BINARY RESOURCES_URI GUID STEPS VR...\n", argv[0]);
        return 2;
    }
    log_all = 1;
    void *lib = open_binary(argv[1], 3);
    FMI2_COSIMULATION(LOAD_FMI2)

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("native", fmi2CoSimulation, argv[3], argv[2], &cb, fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        return 1;
    }
    const int steps = atoi(argv[4]);
    const int n = argc - 5;
    fmi2ValueReference *vr = calloc((size_t)n, sizeof *vr);
    fmi2Real *value = calloc((size_t)n, sizeof *value);
    for (int i = 0; i < n; i++) vr[i] = (fmi2ValueReference)atoi(argv[5 + i]);

    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(fmi2EnterInitializationMode(c));
    CHECK(fmi2ExitInitializationMode(c));
    for (int k = 0; k < steps; k++) CHECK(fmi2DoStep(c, 0.01 * k, 0.01, fmi2True));
    CHECK(fmi2GetReal(c, vr, (size_t)n, value));
    for (int i = 0; i < n; i++) printf("%.17g\n", value[i]);
    CHECK(fmi2Terminate(c));
    fmi2FreeInstance(c);
    dlclose(lib);
    free(vr);
    free(value);
    /* A normal exit, as any host (unloading the FMU first, as most do): exit() runs the exit handlers, the C++ static destructors and
     * _dl_fini. pythonfmu 0.7.0 alone aborts here (its library destructor re-assigns its static
     * interpreter state after the C++ runtime has destroyed it: a use-after-free); the FMU
     * registers an exit handler that releases that state first (fmu_src/controller_fmu/guard.py). */
    return 0;
}
