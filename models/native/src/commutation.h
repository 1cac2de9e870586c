/* The paper's real-time current distribution, Eqs (1)-(4) (mirrors src/maglev/commutation.py):
 * I_dz = F_z / (3 K_f(z_hat)), I_qz = -K2 sin(2a) F_z / (3 sqrt(3) K3 K_f), a = pi x_hat / tau,
 * i_A = i_C = I_dz cos(a + phi), i_B = -i_D = I_qz cos(b + phi), phi = -4pi/3, 0, 4pi/3. */
#ifndef COMMUTATION_H
#define COMMUTATION_H

#include "names.h"

typedef struct {
    double tau, K_f0, K2, K3, x_hat, y_hat;
} Commutation;

/* the 12 coil currents A1..A3, B1..B3, C1..C3, D1..D3 [A] */
void coil_currents(const Commutation *com, double F_z, double z_hat, double out[12]);

#endif
