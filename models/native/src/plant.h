/* The electromechanical plant over one sample: current amplifier, coils, mover (mirrors
 * src/maglev/plant.py): i = i_cmd (1 + eps), u = R i + L (i - i_prev)/h + e. */
#ifndef PLANT_H
#define PLANT_H

#include <stdint.h>

#include "dynamics.h"
#include "rng.h"

typedef struct {
    MotorParams params;
    Mover mover;
    double L;                  /* coil inductance [H] */
    ErrorStream amp;
    double i[N_COILS], u[N_COILS], wrench[6];
} Plant;

typedef struct {               /* what the plant is built from besides the motor */
    double inductance, amp_err;
    const char *amp_dist;
    int amp_per_coil;
    int64_t seed;
    int n_sub;
} PlantOptions;

int plant_init(Plant *pl, const MotorParams *p, const Body *body, const double q0[6],
               const PlantOptions *opt, char *msg);
void plant_step(Plant *pl, const double i_cmd[N_COILS], double h);

#endif
