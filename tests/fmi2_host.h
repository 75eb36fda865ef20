/*
 * fmi2_host.h: what a minimal FMI 2.0 test importer needs around dlopen (the
 * C hosts the tests compile with satfmu.fmu_src.cc and run, e.g. under
 * valgrind): a logger that prints every message that is not fmi2OK, a symbol
 * lookup that ends the program when a function is missing, and
 *   LOAD(fmi2XxxTYPE, fmi2Xxx)  declares fmi2Xxx and loads it from `lib`;
 *   CHECK(call)                 returns 1 from main when call is not fmi2OK.
 */
#ifndef FMI2_HOST_H
#define FMI2_HOST_H

#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    (void)category;
    if (status != fmi2OK) fprintf(stderr, "[%s status %d] %s\n", name, (int)status, message);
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
#define CHECK(call)                                                                 \
    do {                                                                            \
        if ((call) != fmi2OK) {                                                     \
            fprintf(stderr, "failed: %s (line %d)\n", #call, __LINE__);              \
            return 1;                                                               \
        }                                                                           \
    } while (0)

#endif
