/*
 * VanDerPol: the Van der Pol oscillator
 *     dx0/dt = x1,   dx1/dt = mu (1 - x0^2) x1 - x0
 * integrated inside fmi3DoStep by the classical fourth-order Runge-Kutta method with n equal
 * substeps, n the smallest number that makes them no longer than h_max.
 */
#include <math.h>

#include "model.h"

size_t model_state_size(void) { return 0; }

int model_exit_initialization(Instance *m) {
    if (!(F64(m, h_max) > 0.0)) {
        fmu_error(m, "h_max = %g: must be > 0", F64(m, h_max));
        return -1;
    }
    return 0;
}

void model_inputs_changed(Instance *m) { (void)m; }

static void rhs(double mu, const double x[2], double dx[2]) {
    dx[0] = x[1];
    dx[1] = mu * (1.0 - x[0] * x[0]) * x[1] - x[0];
}

int model_do_step(Instance *m, double t, double h, Step *s) {
    double x[2], k1[2], k2[2], k3[2], k4[2], y[2], mu = F64(m, mu), dt;
    long n = (long)ceil(h / F64(m, h_max) - 1e-9), k;
    int i;
    (void)t; (void)s;
    if (n < 1) n = 1;
    dt = h / (double)n;
    x[0] = F64(m, x0);
    x[1] = F64(m, x1);
    for (k = 0; k < n; k++) {
        rhs(mu, x, k1);
        for (i = 0; i < 2; i++) y[i] = x[i] + 0.5 * dt * k1[i];
        rhs(mu, y, k2);
        for (i = 0; i < 2; i++) y[i] = x[i] + 0.5 * dt * k2[i];
        rhs(mu, y, k3);
        for (i = 0; i < 2; i++) y[i] = x[i] + dt * k3[i];
        rhs(mu, y, k4);
        for (i = 0; i < 2; i++) x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    F64(m, x0) = x[0];
    F64(m, x1) = x[1];
    return 0;
}
