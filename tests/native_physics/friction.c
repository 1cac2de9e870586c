/* Flat entry point into the Coulomb friction of the contact (models/native/src dynamics.c)
 * for tests/test_physics_friction.py. */
#include <string.h>

#include "dynamics.h"
#include "testapi.h"

/* A mover run: com (3), foot (2), mu = (mu_static, mu_kinetic), q0, qd0 (6 each), currents
 * (n, 12); out per step: q (6) qd (6) contact v_impact touchdowns contact_force. */
API int t_friction_run(const double *p, const int *free_, const double *com, const double *foot,
                       const double *mu, const double *q0, const double *qd0, int n_sub,
                       const double *currents, int n, double h, double *out, char *msg) {
    MotorParams m = params_of(p);
    static Mover mv;
    Body b = body_of(&m, free_, 0.0);
    int j;
    if (mover_init(&mv, &m, &b, q0, n_sub, msg)) return 1;
    for (j = 0; j < 6; j++) mv.qd[j] = b.free[j] ? qd0[j] : 0.0;
    if (mover_set_mass(&mv, com, foot, msg) || mover_set_friction(&mv, mu[0], mu[1], msg))
        return 1;
    mover_rows(&mv, currents, n, h, out);
    return 0;
}
