/* The plant as a Model Exchange system (mirrors src/maglev/plant_me.py, whose docstring says
 * what it holds): continuous states q (6), qd (6), the coil temperatures (12), the coil
 * currents (12; states with the current loop, else 0); derivatives from the mover's RK4
 * right-hand side (mover_derivative), thermal_rate and current_rate; the stator contact as
 * event indicators with the CS plant's impact law; at time events every period the ideal
 * amplifier's error redrawn, or the current loop's PI (current_loop_control). */
#ifndef PLANT_ME_H
#define PLANT_ME_H

#include "names.h"

#include "constants.h"   /* N_STATES, UNARMED, SAMPLE_SLACK */
#include "plant.h"

#define ME_N_INDICATORS 2

/* The ME state besides the plant it integrates (a Plant built as the CS plant's: plant_init,
 * mover_set_*), which every function takes beside it */
typedef struct {
    double sample;             /* [s] the ideal amplifier error's period */
    double period;             /* [s] of the time events: sample, or 1/loop_rate */
    double time, x[N_STATES];
    double i_cmd[N_COILS], eps[N_COILS];
    long k_sample;             /* time events so far */
    double u[N_COILS];         /* current loop: the PI's voltage over the period */
    double Linv[N_COILS][N_COILS];   /* current loop: Lm^-1 */
    int resting, touchdowns;
    double v_impact;
    int held_valid;            /* held[] is what mover_hold_currents was given */
    double held[N_COILS];
} PlantME;

/* 0, or 1 with the reason in msg (MESSAGE_MAX) when the plant has an option ME lacks */
int plant_me_support_error(const Plant *pl, char *msg);
/* The ME state of pl, a plant just initialised; 0, or 1 with the reason in msg */
int plant_me_init(PlantME *me, const Plant *pl, double sample, char *msg);
/* the states with the current loop, else i_cmd (1 + eps) */
void plant_me_currents(const PlantME *me, const Plant *pl, double i[N_COILS]);
void plant_me_derivatives(PlantME *me, Plant *pl, double dx[N_STATES]);
void plant_me_indicators(PlantME *me, Plant *pl, double z[ME_N_INDICATORS]);
/* 1 and the next time event (the loop's next period, the ideal amplifier's next draw) in
 * *t, or 0 (no errors to draw) */
int plant_me_next_sample(const PlantME *me, const Plant *pl, double *t);
/* the discrete part at an event at me->time; 1 if x changed */
int plant_me_event_update(PlantME *me, Plant *pl);
/* the CS plant's outputs at (time, x): u = R i + s e (ideal, L = 0) or the PI's held u */
void plant_me_outputs(PlantME *me, Plant *pl, double pose[6], double twist[6],
                      double u[N_COILS], double i[N_COILS], double wrench[6]);

#endif
