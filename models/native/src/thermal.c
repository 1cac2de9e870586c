#include "thermal.h"

#include <math.h>

#include "params.h"

double resistance_at(double R20, double alpha, double T) {
    return R20 * (1.0 + alpha * (T - T_REF));
}

double thermal_step(double T, double P, double T_mover, double C_th, double R_th, double h) {
    double T_inf = T_mover + P * R_th;
    return T + (T_inf - T) * (-expm1(-h / (R_th * C_th)));
}

double thermal_rate(double T, double P, double T_mover, double C_th, double R_th) {
    return (T_mover + P * R_th - T) / (R_th * C_th);
}

double kf_scale(double beta, double T_magnet, double T_mref) {
    return 1.0 + beta * (T_magnet - T_mref);
}

int check_thermal_options(const ThermalOptions *t, char *msg) {
    const char *pos_names[] = {"C_th", "R_th", "T_coil0", "T_mover"};
    const double pos[] = {t->C_th, t->R_th, t->T_coil0, t->T_mover};
    const char *fin_names[] = {"alpha_R", "beta_Kf", "T_magnet0", "T_magnet_ref",
                               "T_magnet_drift"};
    const double fin[] = {t->alpha_R, t->beta_Kf, t->T_magnet0, t->T_magnet_ref,
                          t->T_magnet_drift};
    int j;
    for (j = 0; j < 4; j++)
        if (check_positive(pos_names[j], pos[j], msg)) return 1;
    for (j = 0; j < 5; j++)
        if (check_finite(fin_names[j], fin[j], msg)) return 1;
    return 0;
}
