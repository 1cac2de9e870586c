/* Takeoff/landing controller FMU, native flavour: the paper's false air-gap strategy
 * (src/controller.c). Its variables are declared in models/interface.py. */
#include <stdio.h>

#include "controller_ports.h"
#include "ranges.h"

typedef struct { Logic logic; } State;
const size_t MODEL_STATE_SIZE = sizeof(State);

int model_initialize(Values *v, void *state, char *msg) {
    State *s = state;
    Commutation com = ports_commutation(v);
    char why[MESSAGE_MAX] = "";
    if (false_gap_init(&s->logic, v->r[VR_z_ce], v->r[VR_P_zmin], v->r[VR_dT_frac], v->r[VR_m],
                       v->r[VR_g], &com, v->r[VR_t_c], v->r[VR_power_err], v->r[VR_i_max], why)) {
        snprintf(msg, MESSAGE_MAX, "FalseGapController: %s", why);
        return 1;
    }
    v->r[VR_z_cf] = s->logic.plan.z_cf;
    v->r[VR_t_run] = s->logic.plan.t_run;
    v->r[VR_dT] = s->logic.plan.dT;
    v->r[VR_P_zmax] = s->logic.plan.P_zmax;
    return check_ranges(v, msg);
}

int model_do_step(Values *v, void *state, double t, double h, char *msg) {
    (void)h; (void)msg;
    ports_step(v, &((State *)state)->logic, t);
    return 0;
}
