/* Flat entry points into the plant's valid domain (models/native/src/domain.c) for
 * tests/test_physics_domain.py. */
#include "domain.h"
#include "message.h"
#include "testapi.h"

/* p: params_of's vector; foot: n_foot points (x, y); returns 0 or 1 with msg */
API int t_domain_state_error(const double *p, const double *q, const double *twist,
                             int n_foot, const double *foot, char *msg) {
    MotorParams m = params_of(p);
    double coils[N_OUTLINE][2];
    domain_coil_outline(&m, coils);
    return domain_state_error(&m, q, twist, n_foot, (const double (*)[2])foot,
                              (const double (*)[2])coils, msg);
}

API int t_domain_current_error(const double *i_cmd, char *msg) {
    return domain_current_error(i_cmd, msg);
}
