/* The electromechanical plant over one sample: current amplifier, coils, mover (mirrors
 * src/maglev/plant.py). Ideal amplifier (the paper's): i = i_cmd (1 + eps),
 * u = R i + L (i - i_prev)/h + e. Current loop: PI on the coils' R-L at the loop rate, the
 * mover stepped per loop period with the period's mean current. Options: R(T) with a
 * lumped thermal model per coil, K_f(T_magnet) as a scale s on the currents the field sees
 * and on the back-EMF. */
#ifndef PLANT_H
#define PLANT_H

#include "names.h"
#include "constants.h"   /* the values shared with src/maglev */

#include <stdint.h>

#include "dynamics.h"
#include "electrics.h"
#include "noise.h"
#include "thermal.h"

typedef struct {
    MotorParams params;
    Mover mover;
    double L;                  /* coil inductance [H] */
    double M_adjacent, M_outer;
    int coupled, loop_on, R_of_T, scaled;
    ErrorStream amp;
    CurrentLoop loop;
    ThermalOptions temps;
    double T[N_COILS], R[N_COILS];   /* coil temperatures [K], resistances [ohm] */
    double time, s;                  /* elapsed time [s], K_f scale */
    double h_max;                    /* longest internal step [s] */
    int touchdowns0;                 /* the mover's touchdown count at the step's start */
    double i[N_COILS], u[N_COILS], wrench[6];
    int full;                        /* M_units with the ideal amplifier: Lfull in u */
    double Lfull[N_COILS][N_COILS];
} Plant;

typedef struct {               /* what the plant is built from besides the motor */
    double inductance, amp_err;
    const char *amp_dist;
    int amp_per_coil;
    int64_t seed;
    int n_sub;                 /* RK4 steps per internal step */
    double h_max;              /* longest internal step [s] (INFINITY: one per sample) */
    const char *amplifier;     /* "ideal" or "current_loop" */
    double M_adjacent, M_outer;
    int M_units;               /* the coupling between units from the geometry */
    LoopOptions loop;
    ThermalOptions temps;
} PlantOptions;

/* the options of the paper's plant, the defaults of plant.py: ideal amplifier, no coupling,
 * thermal model off, every temperature at T_REF */
void plant_options_default(PlantOptions *o);
int plant_init(Plant *pl, const MotorParams *p, const Body *body, const double q0[6],
               const PlantOptions *opt, char *msg);
void plant_step(Plant *pl, const double i_cmd[N_COILS], double h);
/* 0, or 1 with the reason in msg (MESSAGE_MAX) when a communication step h is refused */
int plant_step_error(const Plant *pl, double h, char *msg);
double plant_T_magnet(const Plant *pl);
/* the contact output: resting at the step's end or touched down during the step */
int plant_contact(const Plant *pl);
/* 0, or 1 with the reason in msg (MESSAGE_MAX) when the state has left the model's valid
 * domain (domain.h) */
int plant_domain_error(Plant *pl, char *msg);

#endif
