/* The physical ranges of a model's Real parameters (models/interface.py RANGES, written into
 * variables.h by the build): the same check and message as interface.range_error; and the
 * values of its choice parameters (CHOICES), as interface.choice_error. */
#include "ranges.h"

#include <stdio.h>

#include "params.h"

int check_ranges(const Values *v, char *msg) {
    int k;
    for (k = 0; k < N_RANGES; k++) {
        const RangeInfo *r = &RANGES[k];
        double x = v->r[r->vr];
        if (!(r->min <= x && x <= r->max)) {
            char a[32], b[32], c[32];
            snprintf(msg, MESSAGE_MAX, "%s: parameter %s = %s is outside its range [%s, %s]%s",
                     MODEL_IDENTIFIER_STRING, VARIABLES[r->vr].name, repr_double(x, a),
                     repr_double(r->min, b), repr_double(r->max, c), r->unit);
            return 1;
        }
    }
    return 0;
}

int check_choices(const Values *v, char *msg) {
    int k, j, n;
    for (k = 0; k < N_CHOICES; k++) {
        const ChoiceInfo *c = &CHOICES[k];
        int x = v->i[c->vr];
        if (x < 1 || x > c->n) {
            n = snprintf(msg, MESSAGE_MAX, "%s: parameter %s = %d must be one of",
                         MODEL_IDENTIFIER_STRING, VARIABLES[c->vr].name, x);
            for (j = 0; j < c->n && n > 0 && n < MESSAGE_MAX; j++)
                n += snprintf(msg + n, MESSAGE_MAX - n, "%s %d (%s)", j ? "," : "", j + 1,
                              c->items[j]);
            return 1;
        }
    }
    return 0;
}
