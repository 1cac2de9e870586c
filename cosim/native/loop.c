/*
 * cosim's stepping loop in C: the call plan of one macro step (cosim/plan.py) run over a
 * range of grid points, with the recording copies, and back to Python only when a call
 * returns something worse than fmi2Warning or the range ends (events and progress ticks are
 * range ends). Compiled on first use by cosim/native_loop.py; the Python loop in
 * cosim/stepping.py does the same calls in the same order, so both give the same bits.
 * Plain C99, no FMI headers: the fmi2 functions are called through these prototypes.
 */
#include <stddef.h>
#include <string.h>

typedef void (*AnyFn)(void);
typedef int (*TransferFn)(void *component, const unsigned int *vr, size_t n, void *values);
typedef int (*DoStepFn)(void *component, double t, double h, int no_set_prior);

enum { OP_MOVE = 0, OP_SET = 1, OP_GET = 2, OP_STEP = 3 };

typedef struct {
    int kind;
    AnyFn fn;                 /* fmi2Set<Kind>, fmi2Get<Kind> or fmi2DoStep */
    void *component;
    const unsigned int *vr;
    size_t n;
    void *ptr;                /* values (set/get); destination (move) */
    const void *src;          /* move: source */
    size_t bytes;             /* move: length */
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
    int n_warnings;                 /* out: fmi2Warning returns; the first MAX_WARNINGS: */
    long long warning_k[MAX_WARNINGS];
    int warning_op[MAX_WARNINGS];
} LoopState;

#if defined(_WIN32)
#define EXPORT __declspec(dllexport)
#else
#define EXPORT __attribute__((visibility("default")))
#endif

/* Steps s->k .. k_end - 1: at each, the recording copy if due, then every op with
 * t = start + k h. Returns 0, or the status of the call that stopped it (s->op, s->k). */
EXPORT int cosim_loop(const Op *ops, int n_ops, const RecordCopy *rec, int n_rec,
                      long long k_end, double start, double h, long long dec, LoopState *s) {
    s->n_warnings = 0;
    for (; s->k < k_end; s->k++) {
        double t;
        int i;
        if (s->k == s->next_rec) {
            for (i = 0; i < n_rec; i++)
                memmove(rec[i].base + (size_t)s->row * rec[i].row_bytes, rec[i].src,
                        rec[i].row_bytes);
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
            if (o->kind == OP_STEP)
                st = ((DoStepFn)o->fn)(o->component, t, h, 1);
            else
                st = ((TransferFn)o->fn)(o->component, o->vr, o->n, o->ptr);
            if (st == 0) continue;
            if (st == 1) {                  /* fmi2Warning: logged by Python, go on */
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
