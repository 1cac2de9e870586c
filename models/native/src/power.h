/* Mechanical output power from the lift coils' terminal quantities (Eqs 20-25) and the
 * measurement's error models (mirrors src/maglev/power.py). */
#ifndef POWER_H
#define POWER_H

#include <stdint.h>

#include "rng.h"

#define N_LIFT 6          /* coils A1..A3, C1..C3 */
#define WINDOW_MAX 4096   /* longest moving average */

enum { METER_NONE, METER_PAPER, METER_SENSOR };

typedef struct {
    double R_hat, lsb_u, lsb_i;
    int model, window, count, head;
    ErrorStream rel, noise_u, noise_i;
    double hist[WINDOW_MAX][3];   /* ring of the last `window` (P_z, P_elec, P_R) */
} PowerMeter;

/* (P_z, P_elec, P_R) [W] for voltages u and currents i of the lift coils */
void lift_power(const double u[N_LIFT], const double i[N_LIFT], double R_hat, double out[3]);
double quantise(double x, double lsb);

typedef struct {
    double R_hat, power_err, sigma_u, sigma_i, lsb_u, lsb_i;
    const char *model;   /* none | paper | sensor */
    int window;
    int64_t seed;
} MeterOptions;

int power_meter_init(PowerMeter *pm, const MeterOptions *opt, char *msg);
void power_meter_measure(PowerMeter *pm, const double u[N_LIFT], const double i[N_LIFT],
                         double out[3]);

#endif
