#include "noise.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "message.h"
#include "params.h"

static uint64_t splitmix64(uint64_t *x) {
    uint64_t z = (*x += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

void sfc64_seed(Sfc64 *g, int64_t seed, uint32_t stream) {
    uint64_t x = (uint64_t)seed ^ ((uint64_t)stream << 32);
    int j;
    g->a = splitmix64(&x);
    g->b = splitmix64(&x);
    g->c = splitmix64(&x);
    g->w = 1;
    for (j = 0; j < 12; j++) sfc64_next(g);
}

uint64_t sfc64_next(Sfc64 *g) {
    uint64_t t = g->a + g->b + g->w++;
    g->a = g->b ^ (g->b >> 11);
    g->b = g->c + (g->c << 3);
    g->c = ((g->c << 24) | (g->c >> 40)) + t;
    return t;
}

/* [0, 1) from the top 53 bits */
static double sfc64_uniform(Sfc64 *g) {
    return (double)(sfc64_next(g) >> 11) * (1.0 / 9007199254740992.0);
}

int error_stream_init(ErrorStream *s, double size, const char *distribution, int64_t seed,
                      int width, uint32_t stream, char *msg) {
    if (!(isfinite(size) && size >= 0)) {
        char r[32];
        snprintf(msg, MESSAGE_MAX, "error size = %s must be a finite number >= 0",
                 repr_double(size, r));
        return 1;
    }
    if (strcmp(distribution, "uniform") != 0 && strcmp(distribution, "gaussian") != 0) {
        snprintf(msg, MESSAGE_MAX, "error distribution '%s' is not one of uniform, gaussian",
                 distribution);
        return 1;
    }
    s->size = size;
    s->gaussian = strcmp(distribution, "gaussian") == 0;
    s->width = width;
    sfc64_seed(&s->gen, seed, stream);
    return 0;
}

void error_stream_draw(ErrorStream *s, double *out) {
    int j;
    for (j = 0; j < s->width; j++) {
        if (s->size == 0) {
            out[j] = 0.0;
        } else if (!s->gaussian) {
            out[j] = s->size * (2.0 * sfc64_uniform(&s->gen) - 1.0);
        } else {
            double u1 = sfc64_uniform(&s->gen), u2 = sfc64_uniform(&s->gen);
            out[j] = s->size * (sqrt(-2.0 * log(1.0 - u1)) * cos(TWO_PI * u2));
        }
    }
}
