/* Flat entry points for the wrench's fast paths (tests/test_wrench_fast.py): one WrenchModel
 * driven through a sequence of calls, as the plant drives it. */
#include <string.h>

#include "testapi.h"
#include "wrench.h"

static WrenchModel wm;   /* large: not on the stack */

/* op[s] at pose q[s] (6), out[s] (72): 0 currents i from q (out untouched), 1 the held
 * wrench at q's x, y, z (out[0..5]), 2 Gamma(q) (out[0..71]), 3 the attitude of q (basis
 * kept or rebuilt: out[0] = 1 if rebuilt) */
API void t_wrench_fast(const double *p, int xy_held, const double *i, const int *op,
                       const double *q, int n, double *out) {
    MotorParams m = params_of(p);
    int s;
    wrench_model_init(&wm, &m);
    wm.xy_held = xy_held;
    for (s = 0; s < n; s++) {
        const double *qs = q + 6 * s;
        double *o = out + 72 * s;
        if (op[s] == 0) {
            wrench_model_currents(&wm, qs, i);
        } else if (op[s] == 1) {
            wrench_model_held(&wm, qs, 6, o);
        } else if (op[s] == 2) {
            wrench_model_matrix(&wm, qs, (double (*)[N_COILS])o);
        } else {
            double before[3];
            int was = wm.cached;
            memcpy(before, wm.attitude, sizeof before);
            wrench_model_basis(&wm, qs + 3);
            o[0] = !was || before[0] != wm.attitude[0] || before[1] != wm.attitude[1]
                   || before[2] != wm.attitude[2];
        }
    }
}

/* Gamma at each pose q[s] (6) into out[s] (72) with the angles free[] free and x, y held:
 * the tilting basis; info[2 s] its degree, info[2 s + 1] the references built so far */
API void t_wrench_tilt(const double *p, const int *free, const double *q, int n, double *out,
                       int *info) {
    MotorParams m = params_of(p);
    int s, v;
    wrench_model_init(&wm, &m);
    wm.xy_held = 1;
    for (v = 0; v < 3; v++) wm.tilt_free[v] = free[v];
    for (s = 0; s < n; s++) {
        wrench_model_matrix(&wm, q + 6 * s, (double (*)[N_COILS])(out + 72 * s));
        info[2 * s] = wm.tilt_degree;
        info[2 * s + 1] = wm.tilt_builds;
    }
}
