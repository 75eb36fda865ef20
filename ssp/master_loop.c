/*
 * master_loop.c: the hot loop of the co-simulation master (ssp/master.py), in C.
 *
 * ssp/master.py does everything else (loading, instantiation, parameters, initialisation, the
 * checks and the error messages) and calls sm_run once per chunk of communication steps. One
 * communication step k, from t = t0 + k h to t + h, for every component in order:
 *   - Jacobi:       set the inputs of every component, then doStep every one, then get every
 *                   component's outputs;
 *   - Gauss-Seidel: set, doStep, get, one component after the other (a component sees the fresh
 *                   outputs of those before it);
 * then the recorded outputs go into row k + 1 of the result. Inputs are read from the signal
 * vector v (every Real output of the system, as master.py lays it out): straight from v when the
 * sources are contiguous and untransformed, else gathered (and transformed, factor * v + offset,
 * by the SSP connection's linear transformation) into a buffer.
 *
 * The loop stops at the first failure and says where: the step, the component, the call, the
 * FMI status, whether a value was not finite (an output read, or an input after its
 * transformation), or an FMI 3 doStep asking to terminate. It never calls Python; the FMUs may
 * (their logger), which is why the binding calls it with the GIL released.
 *
 * Pure C11 + POSIX clock_gettime (wall time inside the FMU calls, as master.py measures it).
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#if defined(_WIN32)
#  define SM_API __declspec(dllexport)
#else
#  define SM_API __attribute__((visibility("default")))
#endif

/* the FMI calls, as their standards declare them (fmi2Status / fmi3Status are int enums) */
typedef int (*fmi2_set_real)(void *c, const uint32_t vr[], size_t nvr, const double value[]);
typedef int (*fmi2_get_real)(void *c, const uint32_t vr[], size_t nvr, double value[]);
typedef int (*fmi2_do_step)(void *c, double t, double h, int no_set_prior);
typedef int (*fmi3_set_float64)(void *c, const uint32_t vr[], size_t nvr, const double value[], size_t nv);
typedef int (*fmi3_get_float64)(void *c, const uint32_t vr[], size_t nvr, double value[], size_t nv);
typedef int (*fmi3_do_step)(void *c, double t, double h, bool no_set_prior, bool *event, bool *terminate,
                            bool *early, double *last);

/* a function address as the struct holds it (any function pointer type converts to and from it) */
typedef void (*sm_fn)(void);

/* how a component's inputs come from v */
enum { SM_IN_NONE = 0, SM_IN_CONTIGUOUS = 1, SM_IN_GATHER = 2, SM_IN_TRANSFORM = 3 };
/* which call failed */
enum { SM_SET = 1, SM_STEP = 2, SM_GET = 3, SM_TERMINATE = 4 };
/* statuses above this fail the run: fmi2Warning / fmi3Warning = 1 passes */
#define SM_WORST_ACCEPTED 1

/* One component (ssp/master.py _KernelSlot mirrors it). */
typedef struct {
    int32_t fmi;              /* 2 or 3 */
    int32_t in_mode;          /* SM_IN_* */
    void *instance;
    sm_fn set_fn, get_fn, step_fn;  /* fmi2SetReal / fmi3SetFloat64, the get, the doStep */
    int64_t n_in, n_out;
    const uint32_t *in_vr;
    const int64_t *in_src;    /* v index of each input's source (gather, transform) */
    const double *in_fac, *in_off;
    double *in_buf;           /* n_in values handed to the set call (gather, transform) */
    int64_t in_first;         /* v index of the first input (contiguous) */
    const uint32_t *out_vr;
    int64_t out0;             /* v index of the first output */
    double step_s, io_s;      /* wall time inside doStep and inside set/get, accumulated */
} sm_slot;

/* Where a run stopped (ssp/master.py _KernelFailure mirrors it). */
typedef struct {
    int64_t k;                /* the communication step */
    int32_t slot;             /* the component */
    int32_t kind;             /* SM_SET, SM_STEP, SM_GET, SM_TERMINATE */
    int32_t status;           /* the call's status, -1 if it returned none (a non-finite input) */
    int32_t nonfinite;        /* a value was not finite */
    double t;                 /* the instant of the call */
} sm_failure;

SM_API size_t sm_slot_size(void) { return sizeof(sm_slot); }
SM_API size_t sm_failure_size(void) { return sizeof(sm_failure); }

static double sm_clock(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int sm_fail(sm_failure *f, int64_t k, int32_t slot, int32_t kind, int32_t status, int32_t nonfinite, double t)
{
    f->k = k;
    f->slot = slot;
    f->kind = kind;
    f->status = status;
    f->nonfinite = nonfinite;
    f->t = t;
    return 1;
}

/* the inputs of one component from v, and the set call */
static int sm_push(sm_slot *s, int32_t i, const double *v, int64_t k, double t, sm_failure *f)
{
    if (s->n_in == 0)
        return 0;
    const double *values = v + s->in_first;
    if (s->in_mode != SM_IN_CONTIGUOUS) {
        for (int64_t j = 0; j < s->n_in; ++j)
            s->in_buf[j] = v[s->in_src[j]];
        if (s->in_mode == SM_IN_TRANSFORM) {
            double check = 0.0;   /* NaN or Inf anywhere gives NaN, finite values 0 */
            for (int64_t j = 0; j < s->n_in; ++j) {
                s->in_buf[j] = s->in_buf[j] * s->in_fac[j] + s->in_off[j];
                check += s->in_buf[j] * 0.0;
            }
            if (check != 0.0)
                return sm_fail(f, k, i, SM_SET, -1, 1, t);
        }
        values = s->in_buf;
    }
    const double c0 = sm_clock();
    const int st = s->fmi == 2
        ? ((fmi2_set_real)s->set_fn)(s->instance, s->in_vr, (size_t)s->n_in, values)
        : ((fmi3_set_float64)s->set_fn)(s->instance, s->in_vr, (size_t)s->n_in, values, (size_t)s->n_in);
    s->io_s += sm_clock() - c0;
    return st > SM_WORST_ACCEPTED ? sm_fail(f, k, i, SM_SET, st, 0, t) : 0;
}

static int sm_step(sm_slot *s, int32_t i, double t, double h, int64_t k, sm_failure *f)
{
    const double c0 = sm_clock();
    int st;
    bool terminate = false;
    if (s->fmi == 2) {
        st = ((fmi2_do_step)s->step_fn)(s->instance, t, h, 1);
    } else {
        bool event = false, early = false;
        double last = t;
        st = ((fmi3_do_step)s->step_fn)(s->instance, t, h, true, &event, &terminate, &early, &last);
    }
    s->step_s += sm_clock() - c0;
    if (st > SM_WORST_ACCEPTED)
        return sm_fail(f, k, i, SM_STEP, st, 0, t);
    if (terminate)
        return sm_fail(f, k, i, SM_TERMINATE, st, 0, t);
    return 0;
}

/* the get call of one component into v, and the finiteness check of what it read */
static int sm_pull(sm_slot *s, int32_t i, double *v, int64_t k, double t, sm_failure *f)
{
    if (s->n_out == 0)
        return 0;
    double *out = v + s->out0;
    const double c0 = sm_clock();
    const int st = s->fmi == 2
        ? ((fmi2_get_real)s->get_fn)(s->instance, s->out_vr, (size_t)s->n_out, out)
        : ((fmi3_get_float64)s->get_fn)(s->instance, s->out_vr, (size_t)s->n_out, out, (size_t)s->n_out);
    s->io_s += sm_clock() - c0;
    if (st > SM_WORST_ACCEPTED)
        return sm_fail(f, k, i, SM_GET, st, 0, t);
    double check = 0.0;
    for (int64_t j = 0; j < s->n_out; ++j)
        check += out[j] * 0.0;
    return check != 0.0 ? sm_fail(f, k, i, SM_GET, st, 1, t) : 0;
}

/*
 * Communication steps k0 .. k1 - 1 (see the file comment). rows: the result, row k + 1 written
 * after step k, n_cols values per row: v itself (record NULL, n_cols = len(v)) or v[record[j]].
 * Returns 0, or 1 with f filled (the row of the failing step is not written).
 */
SM_API int sm_run(sm_slot *slots, int32_t n_slots, double *v, double t0, double h, int64_t k0, int64_t k1,
                  int32_t gauss_seidel, double *rows, int64_t n_cols, const int64_t *record, sm_failure *f)
{
    for (int64_t k = k0; k < k1; ++k) {
        const double t = t0 + (double)k * h, t1 = t0 + (double)(k + 1) * h;
        if (gauss_seidel) {
            for (int32_t i = 0; i < n_slots; ++i)
                if (sm_push(&slots[i], i, v, k, t, f) || sm_step(&slots[i], i, t, h, k, f)
                    || sm_pull(&slots[i], i, v, k, t1, f))
                    return 1;
        } else {
            for (int32_t i = 0; i < n_slots; ++i)
                if (sm_push(&slots[i], i, v, k, t, f))
                    return 1;
            for (int32_t i = 0; i < n_slots; ++i)
                if (sm_step(&slots[i], i, t, h, k, f))
                    return 1;
            for (int32_t i = 0; i < n_slots; ++i)
                if (sm_pull(&slots[i], i, v, k, t1, f))
                    return 1;
        }
        double *row = rows + (k + 1) * n_cols;
        if (record == NULL)
            memcpy(row, v, (size_t)n_cols * sizeof(double));
        else
            for (int64_t j = 0; j < n_cols; ++j)
                row[j] = v[record[j]];
    }
    return 0;
}
