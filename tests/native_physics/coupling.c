/* Flat entry point into the coupling between units (models/native/src/electrics.c) for
 * tests/test_physics_coupling.py. */
#include <string.h>

#include "electrics.h"
#include "testapi.h"

/* out: 12 x 12 row-major [H] */
API void t_unit_coupling(const double *p, int nr, int nz, double *out) {
    MotorParams m = params_of(p);
    double M[N_COILS][N_COILS];
    unit_coupling(&m, nr, nz, M);
    memcpy(out, M, sizeof M);
}
