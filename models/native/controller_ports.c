#include "controller_ports.h"

Commutation ports_commutation(const Values *v) {
    Commutation c;
    c.tau = v->r[VR_tau];
    c.K_f0 = v->r[VR_K_f0];
    c.K2 = v->r[VR_K2];
    c.K3 = v->r[VR_K3];
    c.x_hat = v->r[VR_x_hat];
    c.y_hat = v->r[VR_y_hat];
    return c;
}

void ports_step(Values *v, Logic *lg, double t) {
    v->i[VR_mode] = logic_update(lg, t, v->r[VR_P_z], v->i[VR_levitate]);
    logic_currents(lg, &v->r[GROUP_currents]);
    v->r[VR_F_z_cmd] = logic_force_command(lg);
    v->i[VR_saturated] = logic_saturated(lg);
}
