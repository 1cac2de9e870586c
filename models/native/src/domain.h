/* Where the plant model holds, and how a state that left it is reported (mirrors
 * src/maglev/domain.py, which gives the reasons for each bound). */
#ifndef DOMAIN_H
#define DOMAIN_H

#include "names.h"
#include "constants.h"   /* the values shared with src/maglev */

#include "params.h"

#define N_OUTLINE 16          /* four corners per unit */

/* corners (x, y) of each unit's bounding rectangle, units A, B, C, D */
void domain_coil_outline(const MotorParams *p, double out[N_OUTLINE][2]);
/* 0, or 1 with "input i_A1 = nan is not finite" in msg */
int domain_current_error(const double i_cmd[12], char *msg);
/* 0, or 1 with the reason in msg: pose q, twist, the footprint's n_foot contact points and
 * the coil outline */
int domain_state_error(const MotorParams *p, const double q[6], const double twist[6],
                       int n_foot, const double foot[][2], const double coils[N_OUTLINE][2],
                       char *msg);

#endif
