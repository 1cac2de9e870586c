/* Takeoff/landing logic as state machines (mirrors src/maglev/controller.py): the paper's
 * false air-gap strategy and the naive desired-gap baseline of Fig 3. */
#ifndef CONTROLLER_H
#define CONTROLLER_H

#include "names.h"

#include "commutation.h"
#include "strategy.h"

enum { LANDED = 0, RISING = 1, HOVERING = 2, DESCENDING = 3 };

typedef struct {
    int naive;                 /* 1: the desired-gap baseline */
    double z_ce, P_zmin, F_z, P_zt, t_start;
    int mode;
    Plan plan;
    double i_rise[12], i_hover[12];   /* within the current limit (limits.h) */
    double F_rise, F_hover;            /* the lift they give at the assumed height */
    int sat_rise, sat_hover;           /* the limit scaled them down */
} Logic;

/* 0 ok, else non-zero with a message naming the parameter; a violated condition of
 * section 3 is an error too (the message lists every violated one). */
int false_gap_init(Logic *lg, double z_ce, double P_zmin, double dT_frac, double m, double g,
                   const Commutation *com, double t_c, double power_err, double i_max,
                   char *msg);
int desired_gap_init(Logic *lg, double z_ce, double m, double g, const Commutation *com,
                     double i_max, char *msg);
/* sample the inputs at time t; returns the mode that holds over the next sample */
int logic_update(Logic *lg, double t, double P_z, int levitate);
/* the 12 coil currents of the mode, and the lift force they are computed for */
void logic_currents(const Logic *lg, double out[12]);
double logic_force_command(const Logic *lg);
int logic_saturated(const Logic *lg);     /* the mode's command hit the current limit */

#endif
