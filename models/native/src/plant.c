#include "plant.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "message.h"
#include "params.h"

static void update_outputs(Plant *pl, const double i_prev[N_COILS], double h) {
    double emf[N_COILS];
    int j;
    mover_coil_outputs(&pl->mover, pl->wrench, emf);
    for (j = 0; j < N_COILS; j++) {
        double u = pl->params.R * pl->i[j] + emf[j];
        if (pl->L != 0) u += pl->L * (pl->i[j] - i_prev[j]) / h;
        pl->u[j] = u;
    }
}

int plant_init(Plant *pl, const MotorParams *p, const Body *body, const double q0[6],
               const PlantOptions *opt, char *msg) {
    double zeros[N_COILS] = {0};
    if (!(isfinite(opt->inductance) && opt->inductance >= 0)) {
        char r[32];
        snprintf(msg, MESSAGE_MAX, "parameter L_coil = %s must be a finite number >= 0",
                 repr_double(opt->inductance, r));
        return 1;
    }
    memset(pl, 0, sizeof *pl);
    pl->params = *p;
    if (mover_init(&pl->mover, p, body, q0, opt->n_sub, msg)) return 1;
    pl->L = opt->inductance;
    if (error_stream_init(&pl->amp, opt->amp_err, opt->amp_dist, opt->seed,
                          opt->amp_per_coil ? N_COILS : 1, STREAM_AMPLIFIER, msg))
        return 1;
    update_outputs(pl, zeros, 1.0);
    return 0;
}

void plant_step(Plant *pl, const double i_cmd[N_COILS], double h) {
    double i_prev[N_COILS], eps[N_COILS];
    int j;
    memcpy(i_prev, pl->i, sizeof i_prev);
    error_stream_draw(&pl->amp, eps);
    for (j = 0; j < N_COILS; j++) pl->i[j] = i_cmd[j] * (1.0 + eps[pl->amp.width > 1 ? j : 0]);
    mover_step(&pl->mover, pl->i, h);
    update_outputs(pl, i_prev, h);
}
