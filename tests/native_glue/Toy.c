/* A toy model for the FMI 2 glue's tests (tests/test_native_glue.py).
 *   parameters: gain (Real, > 0), n (Integer, count offset), flag (Boolean: negate y),
 *               label (String)
 *   input u; outputs y = (flag ? -1 : 1) * sum over steps of gain * u * h,
 *   count = n + steps done, tag = "<label>#<count>" (label cut at 100 characters).
 * The sum lives in the state block, so FMU states and Reset have something to restore. */
#include <math.h>
#include <stdio.h>

#include "model.h"

typedef struct {
    double sum;
    int steps;
} ToyState;

const size_t MODEL_STATE_SIZE = sizeof(ToyState);

static void outputs(Values *v, const ToyState *s) {
    v->r[VR_y] = v->i[VR_flag] ? -s->sum : s->sum;
    v->i[VR_count] = v->i[VR_n] + s->steps;
    snprintf(v->s[SLOT_tag], STRING_MAX, "%.100s#%d", v->s[SLOT_label], v->i[VR_count]);
}

int model_initialize(Values *v, void *state, char *msg) {
    ToyState *s = (ToyState *)state;
    if (!(v->r[VR_gain] > 0.0)) {
        snprintf(msg, MESSAGE_MAX, "Toy: parameter %s = %g must be > 0",
                 VARIABLES[VR_gain].name, v->r[VR_gain]);
        return 1;
    }
    /* sum and steps start at 0: the glue zeroes the state block (model.h), and the reset
     * test relies on the model relying on it */
    outputs(v, s);
    return 0;
}

int model_do_step(Values *v, void *state, double t, double h, char *msg) {
    ToyState *s = (ToyState *)state;
    if (!isfinite(v->r[VR_u])) {
        snprintf(msg, MESSAGE_MAX, "Toy: input u = %g at t = %g is not finite", v->r[VR_u], t);
        return 1;
    }
    s->sum += v->r[VR_gain] * v->r[VR_u] * h;
    s->steps++;
    outputs(v, s);
    return 0;
}
