/*
 * cosim's stepping loop in C: the call plan of one macro step (cosim/plan.py) run over a
 * range of grid points, with the recording copies (into a ring of rows: row r at r % ring, so
 * that a run streamed to its results file holds a bounded number of rows), and back to Python only when a call
 * returns something worse than Warning or the range ends (events and progress ticks are
 * range ends). Compiled on first use by cosim/native_loop.py; the Python loop in
 * cosim/stepping.py does the same calls in the same order, so both give the same bits.
 * Plain C99, no FMI headers: the fmi2/fmi3 functions are called through these prototypes.
 *
 * Two entry points share one body: cosim_loop for plans of FMI 2 calls only (the body
 * compiled without any FMI 3 branch, so the FMI 2 path costs what it always did) and
 * cosim_loop_mixed for plans with FMI 3 calls (fmi3 get/set with nValues, fmi3DoStep with
 * its out-flags, the bool <-> int conversions of FMI 3 Booleans).
 */
#include <stdbool.h>
#include <stddef.h>
#include <string.h>

typedef void (*AnyFn)(void);
typedef int (*TransferFn)(void *component, const unsigned int *vr, size_t n, void *values);
typedef int (*DoStepFn)(void *component, double t, double h, int no_set_prior);
typedef int (*Transfer3Fn)(void *instance, const unsigned int *vr, size_t n_vr, void *values,
                           size_t n_values);
typedef int (*DoStep3Fn)(void *instance, double t, double h, bool no_set_prior,
                         bool *event_handling_needed, bool *terminate_simulation,
                         bool *early_return, double *last_successful_time);

enum { OP_MOVE = 0, OP_SET = 1, OP_GET = 2, OP_STEP = 3,
       OP_SET3 = 4, OP_GET3 = 5, OP_STEP3 = 6,
       OP_BOOL_TO_INT = 7, OP_INT_TO_BOOL = 8 };

/* returned when an fmi3DoStep set terminateSimulation or earlyReturn (s->flags says which,
 * s->status holds the call's own status) */
#define FLAGGED 16
#define FLAG_TERMINATE 1
#define FLAG_EARLY_RETURN 2

typedef struct {
    int kind;
    AnyFn fn;                 /* fmi2/fmi3 Set<Type>, Get<Type> or DoStep */
    void *component;
    const unsigned int *vr;
    size_t n;                 /* values (set/get); count (conversions) */
    void *ptr;                /* values (set/get); destination (move, conversion) */
    const void *src;          /* move, conversion: source */
    size_t bytes;             /* move: length */
    size_t n_vr;              /* FMI 3 set/get: value references (n values: an array's
                                 elements share one reference) */
} Op;

typedef struct {              /* one value kind's row of the recording */
    char *base;               /* row 0 */
    size_t row_bytes;
    const void *src;          /* the store's get-region */
} RecordCopy;

#define MAX_WARNINGS 64

typedef struct {
    long long k, row, next_rec;     /* in and out: where the loop is */
    int status, op;                 /* out: the failing call (status > 1) */
    int n_warnings;                 /* out: Warning returns; the first MAX_WARNINGS: */
    long long warning_k[MAX_WARNINGS];
    int warning_op[MAX_WARNINGS];
    /* FMI 3 only (cosim_loop_mixed) */
    int flags;                      /* out, with FLAGGED: FLAG_TERMINATE | FLAG_EARLY_RETURN */
    double last_successful_time;    /* out, with FLAGGED */
    long long n_event_requests;     /* out: fmi3DoStep returned eventHandlingNeeded */
    long long *event_k;             /* in, per op: -1, or the first k it did so (kept) */
    long long ring;                 /* in: rows in the recording (row r is at r % ring) */
} LoopState;

#if defined(_WIN32)
#define EXPORT __declspec(dllexport)
#else
#define EXPORT __attribute__((visibility("default")))
#endif
#if defined(__GNUC__) || defined(__clang__)
#define BODY static inline __attribute__((always_inline))
#else
#define BODY static inline
#endif

/* An FMI 3 op (kind > OP_STEP): its status, -1 for a conversion, FLAGGED for a step that
 * asked to terminate or returned early. */
static int fmi3_op(const Op *o, double t, double h, LoopState *s, int i) {
    size_t j;
    switch (o->kind) {
    case OP_SET3:
    case OP_GET3:
        return ((Transfer3Fn)o->fn)(o->component, o->vr, o->n_vr, o->ptr, o->n);
    case OP_STEP3: {
        bool event = false, terminate = false, early = false;
        double last = t;
        int st = ((DoStep3Fn)o->fn)(o->component, t, h, true, &event, &terminate, &early,
                                    &last);
        if (event && st <= 1) {
            if (s->event_k[i] < 0) s->event_k[i] = s->k;
            s->n_event_requests++;
        }
        if ((terminate || early) && st <= 2) {
            s->status = st;
            s->op = i;
            s->flags = (terminate ? FLAG_TERMINATE : 0) | (early ? FLAG_EARLY_RETURN : 0);
            s->last_successful_time = last;
            return FLAGGED;
        }
        return st;
    }
    case OP_BOOL_TO_INT:
        for (j = 0; j < o->n; j++)
            ((int *)o->ptr)[j] = ((const unsigned char *)o->src)[j] != 0;
        return -1;
    case OP_INT_TO_BOOL:
        for (j = 0; j < o->n; j++)
            ((bool *)o->ptr)[j] = ((const int *)o->src)[j] != 0;
        return -1;
    }
    return 3;                       /* unknown op: cannot happen (Python builds the plan) */
}

/* Steps s->k .. k_end - 1: at each, the recording copy if due, then every op with
 * t = start + k h. Returns 0, or the status of the call that stopped it (s->op, s->k). */
BODY int loop_body(const Op *ops, int n_ops, const RecordCopy *rec, int n_rec,
                   long long k_end, double start, double h, long long dec, LoopState *s,
                   const int fmi3) {
    s->n_warnings = 0;
    if (fmi3) {
        s->n_event_requests = 0;
        s->flags = 0;
    }
    for (; s->k < k_end; s->k++) {
        double t;
        int i;
        if (s->k == s->next_rec) {
            size_t slot = (size_t)(s->row % s->ring);
            for (i = 0; i < n_rec; i++)
                memmove(rec[i].base + slot * rec[i].row_bytes, rec[i].src, rec[i].row_bytes);
            s->row++;
            s->next_rec += dec;
        }
        t = start + (double)s->k * h;
        for (i = 0; i < n_ops; i++) {
            const Op *o = &ops[i];
            int st;
            if (o->kind == OP_MOVE) {
                memmove(o->ptr, o->src, o->bytes);
                continue;
            }
            if (fmi3 && o->kind > OP_STEP) {
                st = fmi3_op(o, t, h, s, i);
                if (st < 0) continue;
                if (st == FLAGGED) return FLAGGED;
            } else if (o->kind == OP_STEP)
                st = ((DoStepFn)o->fn)(o->component, t, h, 1);
            else
                st = ((TransferFn)o->fn)(o->component, o->vr, o->n, o->ptr);
            if (st == 0) continue;
            if (st == 1) {                  /* Warning: logged by Python, go on */
                if (s->n_warnings < MAX_WARNINGS) {
                    s->warning_k[s->n_warnings] = s->k;
                    s->warning_op[s->n_warnings] = i;
                }
                s->n_warnings++;
                continue;
            }
            s->status = st;
            s->op = i;
            return st;
        }
    }
    return 0;
}

EXPORT int cosim_loop(const Op *ops, int n_ops, const RecordCopy *rec, int n_rec,
                      long long k_end, double start, double h, long long dec, LoopState *s) {
    return loop_body(ops, n_ops, rec, n_rec, k_end, start, h, dec, s, 0);
}

EXPORT int cosim_loop_mixed(const Op *ops, int n_ops, const RecordCopy *rec, int n_rec,
                            long long k_end, double start, double h, long long dec,
                            LoopState *s) {
    return loop_body(ops, n_ops, rec, n_rec, k_end, start, h, dec, s, 1);
}
