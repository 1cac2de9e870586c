#include "commutation.h"

#include <math.h>

#include "params.h"

void coil_currents(const Commutation *c, double F_z, double z_hat, double out[12]) {
    const double phases[3] = {-4 * PI / 3, 0.0, 4 * PI / 3};
    double K_f = c->K_f0 * exp(-PI * z_hat / c->tau);
    double I_dz = F_z / (3 * K_f);
    double I_qz = -c->K2 * sin(2 * PI * c->x_hat / c->tau) * F_z / (3 * sqrt(3.0) * c->K3 * K_f);
    int j;
    for (j = 0; j < 3; j++) {
        double i_ac = I_dz * cos(PI * c->x_hat / c->tau + phases[j]);
        double i_bd = I_qz * cos(PI * c->y_hat / c->tau + phases[j]);
        out[j] = i_ac;
        out[3 + j] = i_bd;
        out[6 + j] = i_ac;
        out[9 + j] = -i_bd;
    }
}
