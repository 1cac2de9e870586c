/* Flat entry point into the controllers' command limit (models/native/src/limits.c) for
 * tests/test_controller_limits.py. */
#include "limits.h"
#include "testapi.h"

/* currents (12) and F (1) limited in place; returns saturated */
API int t_limit_command(double *currents, double *F, double i_max) {
    return limit_command(currents, F, i_max);
}
