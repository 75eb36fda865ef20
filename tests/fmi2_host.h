/*
 * fmi2_host.h: what a minimal FMI 2.0 test importer needs around dlopen (the
 * C hosts the tests compile with satfmu.fmu_src.cc and run, e.g. under
 * valgrind): a logger that prints every message that is not fmi2OK (every
 * message when `log_all` is set), open_binary, a symbol lookup that ends the
 * program when a function is missing, and
 *   LOAD(fmi2XxxTYPE, fmi2Xxx)  declares fmi2Xxx and loads it from `lib`;
 *   LOAD_FMI2(Xxx)              the same, by the function's name without fmi2;
 *   FMI2_COSIMULATION(LOAD_FMI2), FMI2_FMU_STATE(LOAD_FMI2)
 *                               load the Co-Simulation life cycle's functions
 *                               and the FMU state's (get/set/free/serialize);
 *   CHECK(call)                 returns 1 from main when call is not fmi2OK;
 *   STATE_ROUND_TRIP(c, twice)  gets the FMU state, serializes it, deserializes
 *                               it (`twice`: once more, into the existing state),
 *                               sets and frees both (needs FMI2_FMU_STATE loaded).
 */
#ifndef FMI2_HOST_H
#define FMI2_HOST_H

#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

/* print every message, fmi2OK ones too */
static int log_all = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    (void)category;
    if (log_all || status != fmi2OK) fprintf(stderr, "[%s status %d] %s\n", name, (int)status, message);
}

/* dlopen the FMU's binary; the program ends with `status` when it does not load */
static inline void *open_binary(const char *path, int status) {
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        exit(status);
    }
    return lib;
}

static void *symbol(void *lib, const char *name) {
    void *s = dlsym(lib, name);
    if (!s) {
        fprintf(stderr, "missing symbol %s\n", name);
        exit(2);
    }
    return s;
}

#define LOAD(T, name) T *name; { void *s_ = symbol(lib, #name); memcpy(&name, &s_, sizeof(name)); }
#define LOAD_FMI2(name) LOAD(fmi2##name##TYPE, fmi2##name)
#define FMI2_COSIMULATION(X)                                                         \
    X(Instantiate) X(FreeInstance) X(SetupExperiment) X(EnterInitializationMode)    \
    X(ExitInitializationMode) X(Terminate) X(SetReal) X(GetReal) X(DoStep)
#define FMI2_FMU_STATE(X)                                                            \
    X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize)         \
    X(SerializeFMUstate) X(DeSerializeFMUstate)
#define CHECK(call)                                                                 \
    do {                                                                            \
        if ((call) != fmi2OK) {                                                     \
            fprintf(stderr, "failed: %s (line %d)\n", #call, __LINE__);              \
            return 1;                                                               \
        }                                                                           \
    } while (0)
#define STATE_ROUND_TRIP(c, twice)                                                  \
    do {                                                                            \
        fmi2FMUstate s_ = NULL, s2_ = NULL;                                         \
        size_t size_ = 0;                                                           \
        CHECK(fmi2GetFMUstate(c, &s_));                                             \
        CHECK(fmi2SerializedFMUstateSize(c, s_, &size_));                           \
        fmi2Byte *blob_ = malloc(size_);                                            \
        if (!blob_) return 1;                                                       \
        CHECK(fmi2SerializeFMUstate(c, s_, blob_, size_));                          \
        CHECK(fmi2DeSerializeFMUstate(c, blob_, size_, &s2_));                      \
        if (twice) CHECK(fmi2DeSerializeFMUstate(c, blob_, size_, &s2_));           \
        CHECK(fmi2SetFMUstate(c, s2_));                                             \
        free(blob_);                                                                \
        CHECK(fmi2FreeFMUstate(c, &s_));                                            \
        CHECK(fmi2FreeFMUstate(c, &s2_));                                           \
    } while (0)

#endif
