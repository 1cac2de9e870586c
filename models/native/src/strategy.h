/* The false air-gap strategy: z_cf (Eq 14), t_run (Eq 15), P_z(z) (Eq 26), P_zmax (Eq 27)
 * and the four parameter conditions of section 3 (mirrors src/maglev/strategy.py). */
#ifndef STRATEGY_H
#define STRATEGY_H

#include "names.h"
#include "constants.h"   /* the values shared with src/maglev */

typedef struct { double z_cf, t_run, dT, P_zmax; } Plan;

double rise_power(double z, double z_ce, double tau, double m, double g);
double max_power(double z_ce, double tau, double m, double g);
/* z_cf derived once, t_run, Delta T = dT_frac t_run, P_zmax */
Plan plan(double z_ce, double dT_frac, double tau, double m, double g);
/* P_zt [W] of condition 3: the absolute accuracy of the measured power near its largest
 * value, power_err x P_zmax */
double power_accuracy(double power_err, double P_zmax);

/* Writes the violated conditions, "; "-separated, into msg (MESSAGE_MAX bytes); returns how
 * many are violated (0: all hold). */
int check_conditions(double t_run, double dT, double t_c, double P_zt, double P_zmin,
                     double P_zmax, char *msg);

#endif
