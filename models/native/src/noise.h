/* Seeded random errors, the same bit for bit as src/maglev/noise.py (see there for the
 * generator, its seeding and the transforms). */
#ifndef NOISE_H
#define NOISE_H

#include "names.h"
#include "constants.h"   /* the values shared with src/maglev */

#include <stdint.h>

typedef struct { uint64_t a, b, c, w; } Sfc64;

void sfc64_seed(Sfc64 *g, int64_t seed, uint32_t stream);   /* includes the 12 discards */
uint64_t sfc64_next(Sfc64 *g);

typedef struct {
    double size;      /* 0: zeros, nothing drawn */
    int gaussian;     /* 0: uniform on [-size, size]; 1: gaussian, standard deviation size */
    int width;        /* values per draw */
    Sfc64 gen;
} ErrorStream;

/* distribution: "uniform" or "gaussian". 0 ok, else non-zero with a message. */
int error_stream_init(ErrorStream *s, double size, const char *distribution, int64_t seed,
                      int width, uint32_t stream, char *msg);
void error_stream_draw(ErrorStream *s, double *out);           /* width values */

#endif
