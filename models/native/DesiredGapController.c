/* Naive takeoff/landing controller FMU (Fig 3), native flavour: the z_ce current while
 * `levitate` (src/controller.c). Its variables are declared in models/interface.py. */
#include <stdio.h>

#include "controller_ports.h"
#include "ranges.h"

typedef struct { Logic logic; } State;
const size_t MODEL_STATE_SIZE = sizeof(State);

int model_initialize(Values *v, void *state, char *msg) {
    State *s = state;
    Commutation com = ports_commutation(v);
    char why[MESSAGE_MAX] = "";
    if (desired_gap_init(&s->logic, v->r[VR_z_ce], v->r[VR_m], v->r[VR_g], &com, v->r[VR_i_max], why)) {
        snprintf(msg, MESSAGE_MAX, "DesiredGapController: %s", why);
        return 1;
    }
    v->r[VR_z_cf] = v->r[VR_z_ce];
    v->r[VR_t_run] = 0.0;
    return check_ranges(v, msg);
}

int model_do_step(Values *v, void *state, double t, double h, char *msg) {
    (void)h; (void)msg;
    ports_step(v, &((State *)state)->logic, t);
    return 0;
}
