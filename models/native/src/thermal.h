/* Coil and magnet temperatures: R(T), the lumped coil model, K_f(T_magnet) (mirrors
 * src/maglev/thermal.py; temperatures in K). */
#ifndef THERMAL_H
#define THERMAL_H

#include "names.h"
#include "constants.h"   /* the values shared with src/maglev */

typedef struct {
    int enabled;          /* the coils' thermal model runs */
    double alpha_R, T_coil0, T_mover, C_th, R_th;
    double beta_Kf, T_magnet0, T_magnet_ref, T_magnet_drift;
} ThermalOptions;

double resistance_at(double R20, double alpha, double T);     /* R20 (1 + alpha (T - T_REF)) */
/* T after h with the heating power P held: the exact solution of the linear ODE */
double thermal_step(double T, double P, double T_mover, double C_th, double R_th, double h);
/* dT/dt of the same model, C_th dT/dt = P - (T - T_mover)/R_th (Model Exchange) */
double thermal_rate(double T, double P, double T_mover, double C_th, double R_th);
double kf_scale(double beta, double T_magnet, double T_mref);  /* 1 + beta (T_m - T_mref) */
/* 0 ok, else non-zero with "parameter X = v ..." (the order of check_thermal_options) */
int check_thermal_options(const ThermalOptions *t, char *msg);

#endif
