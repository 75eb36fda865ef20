/*
 * core_api.h: the linkage of the C cores' public functions (satdyn, satctl, sattree, treectl).
 *
 * Each core's header defines its <CORE>_API from two switches a build sets:
 *   - <CORE>_BUILD_SHARED: CORE_API_EXPORT, exported with default visibility (the shared
 *     libraries plant/cdynamics.py, plant/ctree.py and controller/tree_controller.py load
 *     with ctypes);
 *   - <CORE>_STATIC: CORE_API_STATIC, `static` (a unity build that #includes the core's .c
 *     files into an FMU's single translation unit; unused functions raise no warning);
 *   - neither: plain external declarations (an FMU compiled with -fvisibility=hidden then
 *     keeps them internal to its binary).
 * A build may also define <CORE>_API itself.
 */
#ifndef CORE_API_H
#define CORE_API_H

#if defined(_WIN32)
#  define CORE_API_EXPORT __declspec(dllexport)
#else
#  define CORE_API_EXPORT __attribute__((visibility("default")))
#endif

#if defined(__GNUC__)
#  define CORE_API_STATIC static __attribute__((unused))
#else
#  define CORE_API_STATIC static
#endif

#endif
