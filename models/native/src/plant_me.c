#include "plant_me.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "message.h"
#include "params.h"

int plant_me_support_error(const Plant *pl, char *msg) {
    if (!pl->loop_on && (pl->L != 0.0 || pl->coupled)) {
        snprintf(msg, MESSAGE_MAX, "L_coil, M_adjacent, M_outer and M_units must be 0 with "
                 "amplifier = 'ideal' in Model Exchange (the ideal amplifier imposes the "
                 "currents: their inductive voltage is the co-simulation plant's sample "
                 "average); amplifier = 'current_loop' has the coil currents as states");
        return 1;
    }
    if (pl->mover.mass || pl->mover.friction) {
        snprintf(msg, MESSAGE_MAX, "the mass-properties (com, foot) and friction (mu_static) "
                 "options are co-simulation only (their contact over the feet and stick-slip "
                 "friction are modes of the mover's substep, with no plain right-hand side)");
        return 1;
    }
    return 0;
}

int plant_me_init(PlantME *me, const Plant *pl, double sample, char *msg) {
    int j;
    if (plant_me_support_error(pl, msg)) return 1;
    if (!(isfinite(sample) && sample > 0)) {
        char r[32];
        snprintf(msg, MESSAGE_MAX, "parameter amp_sample = %s must be a finite number > 0",
                 repr_double(sample, r));
        return 1;
    }
    me->sample = sample;
    me->period = pl->loop_on ? 1.0 / pl->loop.loop_rate : sample;
    if (pl->loop_on) current_loop_inductance_inverse(&pl->loop, me->Linv);
    me->time = 0.0;
    for (j = 0; j < 6; j++) { me->x[j] = pl->mover.q[j]; me->x[6 + j] = pl->mover.qd[j]; }
    for (j = 0; j < N_COILS; j++) {
        me->x[12 + j] = pl->T[j];
        me->x[24 + j] = 0.0;
        me->i_cmd[j] = me->eps[j] = me->held[j] = me->u[j] = 0.0;
    }
    me->k_sample = 0;
    me->resting = pl->mover.contact;
    me->touchdowns = 0;
    me->v_impact = 0.0;
    me->held_valid = 0;
    return 0;
}

void plant_me_currents(const PlantME *me, const Plant *pl, double i[N_COILS]) {
    int j, w = pl->amp.width;
    if (pl->loop_on) {
        memcpy(i, me->x + 24, N_COILS * sizeof(double));
        return;
    }
    for (j = 0; j < N_COILS; j++) i[j] = me->i_cmd[j] * (1.0 + me->eps[w > 1 ? j : 0]);
}

static double scale(const PlantME *me, const Plant *pl) {
    const ThermalOptions *t = &pl->temps;
    if (!pl->scaled) return 1.0;
    return kf_scale(t->beta_Kf, t->T_magnet0 + t->T_magnet_drift * me->time, t->T_magnet_ref);
}

/* the mover holds s i (held again only when it changes) */
static void hold(PlantME *me, Plant *pl) {
    double i[N_COILS], cur[N_COILS], s = scale(me, pl);
    int j;
    plant_me_currents(me, pl, i);
    for (j = 0; j < N_COILS; j++) cur[j] = pl->scaled ? s * i[j] : i[j];
    if (me->held_valid && memcmp(cur, me->held, sizeof cur) == 0) return;
    mover_hold_currents(&pl->mover, cur);
    memcpy(me->held, cur, sizeof cur);
    me->held_valid = 1;
}

static void resistances(const PlantME *me, const Plant *pl, double R[N_COILS]) {
    int j;
    for (j = 0; j < N_COILS; j++)
        R[j] = pl->R_of_T ? resistance_at(pl->params.R, pl->temps.alpha_R, me->x[12 + j])
                          : pl->params.R;
}

/* wrench and s e at x with the held currents (mover_coil_outputs, as the CS plant) */
static void coil_outputs(PlantME *me, Plant *pl, double wrench[6], double emf[N_COILS]) {
    Mover *mv = &pl->mover;
    int j;
    for (j = 0; j < 6; j++) { mv->q[j] = me->x[j]; mv->qd[j] = me->x[6 + j]; }
    mover_coil_outputs(mv, wrench, emf);
    if (pl->scaled) {
        double s = scale(me, pl);
        for (j = 0; j < N_COILS; j++) emf[j] = s * emf[j];
    }
}

void plant_me_derivatives(PlantME *me, Plant *pl, double dx[N_STATES]) {
    Mover *mv = &pl->mover;
    int j;
    hold(me, pl);
    mover_derivative(mv, me->x, mv->z_free && !me->resting, dx);   /* refused options: init */
    if (me->resting) dx[2] = 0.0;       /* z held on the stator (v_z is 0 there) */
    if (pl->temps.enabled) {
        const ThermalOptions *t = &pl->temps;
        double i[N_COILS], R[N_COILS];
        plant_me_currents(me, pl, i);
        resistances(me, pl, R);
        for (j = 0; j < N_COILS; j++)
            dx[12 + j] = thermal_rate(me->x[12 + j], R[j] * i[j] * i[j], t->T_mover, t->C_th,
                                      t->R_th);
    } else {
        for (j = 0; j < N_COILS; j++) dx[12 + j] = 0.0;
    }
    if (pl->loop_on) {
        double wrench[6], emf[N_COILS], R[N_COILS];
        coil_outputs(me, pl, wrench, emf);
        resistances(me, pl, R);
        current_rate((const double (*)[N_COILS])me->Linv, me->x + 24, me->u, emf, R, dx + 24);
    } else {
        for (j = 0; j < N_COILS; j++) dx[24 + j] = 0.0;
    }
}

void plant_me_indicators(PlantME *me, Plant *pl, double z[ME_N_INDICATORS]) {
    Mover *mv = &pl->mover;
    z[0] = z[1] = UNARMED;
    if (!mv->z_free) return;
    if (me->resting) {
        hold(me, pl);
        z[1] = mv->body.m * mv->body.g - mover_lift(mv, me->x);
    } else {
        z[0] = me->x[2] - mv->z_floor;
    }
}

int plant_me_next_sample(const PlantME *me, const Plant *pl, double *t) {
    if (!pl->loop_on && !(pl->amp.size > 0)) return 0;
    *t = (double)me->k_sample * me->period;
    return 1;
}

int plant_me_event_update(PlantME *me, Plant *pl) {
    Mover *mv = &pl->mover;
    double t_next, x0[N_STATES];
    memcpy(x0, me->x, sizeof x0);
    while (plant_me_next_sample(me, pl, &t_next)
           && t_next <= me->time + SAMPLE_SLACK * me->period) {
        if (pl->loop_on) {            /* the PI from the current sensed now */
            memcpy(pl->loop.i, me->x + 24, sizeof pl->loop.i);
            current_loop_control(&pl->loop, me->i_cmd, me->period, me->u);
        } else {
            error_stream_draw(&pl->amp, me->eps);
        }
        me->k_sample++;
    }
    if (mv->z_free && !me->resting && me->x[2] - mv->z_floor <= 0.0) {
        double vz = me->x[8], bounce;      /* touchdown: the CS plant's impact law (v_z > 0:
                                            * its grazing case, plant_me.py) */
        me->v_impact = fabs(vz);
        me->touchdowns++;
        me->x[2] = mv->z_floor;
        bounce = -mv->body.restitution * vz;
        if (bounce > REST_SPEED) {
            me->x[8] = bounce;
        } else {
            me->x[8] = 0.0;
            me->resting = 1;
        }
    }
    if (me->resting) {                      /* lift-off (dynamics.c lift_off) */
        hold(me, pl);
        if (mover_lift(mv, me->x) > mv->body.m * mv->body.g) me->resting = 0;
    }
    return memcmp(x0, me->x, sizeof x0) != 0;
}

void plant_me_outputs(PlantME *me, Plant *pl, double pose[6], double twist[6], double u[N_COILS],
                      double i[N_COILS], double wrench[6]) {
    double emf[N_COILS], R[N_COILS];
    int j;
    hold(me, pl);
    coil_outputs(me, pl, wrench, emf);
    mover_twist(&pl->mover, twist);
    plant_me_currents(me, pl, i);
    resistances(me, pl, R);
    for (j = 0; j < N_COILS; j++) u[j] = pl->loop_on ? me->u[j] : R[j] * i[j] + emf[j];
    for (j = 0; j < 6; j++) pose[j] = me->x[j];
}
