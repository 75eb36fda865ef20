/*
 * core_msg.h: how the C core reports a bad input (satdyn_model.c's parameter
 * checks, satctl.c's settings and robot checks): one message, written into the
 * caller's buffer, and a non-zero return. Header-only (static inline), for the
 * same builds as spatial.h.
 */
#ifndef SATFMU_CORE_MSG_H
#define SATFMU_CORE_MSG_H

#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

/* The caller's message buffer: msg (may be NULL) of len bytes. */
typedef struct {
    char *msg;
    size_t len;
} core_msgbuf;

/* Writes the printf-style message into mb (truncated, always NUL-terminated) and returns 1, so that a
 * check can end with `return core_fail(mb, ...)`. */
#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static inline int core_fail(core_msgbuf *mb, const char *fmt, ...)
{
    if (mb->msg != NULL && mb->len > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(mb->msg, mb->len, fmt, ap);
        va_end(ap);
        mb->msg[mb->len - 1] = '\0';
    }
    return 1;
}

#endif
