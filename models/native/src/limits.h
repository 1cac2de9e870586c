/* The controllers' command limit: every coil current within +-i_max, the command scaled as
 * a whole (mirrors src/maglev/limits.py, which says why). */
#ifndef LIMITS_H
#define LIMITS_H

#include "names.h"

/* 0 ok, else 1 with "parameter i_max = ... must be a finite number > 0" */
int check_limit(double i_max, char *msg);
/* limits currents[12] and *F_z in place; returns 1 when the command saturated */
int limit_command(double currents[12], double *F_z, double i_max);

#endif
