#include "plant.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "domain.h"
#include "message.h"
#include "params.h"

void plant_options_default(PlantOptions *o) {
    memset(o, 0, sizeof *o);
    o->amp_dist = "uniform";
    o->n_sub = 1;
    o->h_max = INFINITY;                             /* Plant(h_max=math.inf) */
    o->amplifier = "ideal";
    o->loop.loop_rate = 100e3; o->loop.bandwidth = 2e3; o->loop.U_max = 48.0;
    o->loop.noise_bandwidth = 20e3;
    o->temps.alpha_R = 3.93e-3; o->temps.T_coil0 = T_REF; o->temps.T_mover = T_REF;
    o->temps.C_th = 21.43; o->temps.R_th = 1.6;     /* ThermalOptions of plant.py */
    o->temps.beta_Kf = -1.2e-3; o->temps.T_magnet0 = T_REF; o->temps.T_magnet_ref = T_REF;
}

static double kf_scale_now(const Plant *pl) {
    if (!pl->scaled) return 1.0;
    return kf_scale(pl->temps.beta_Kf, plant_T_magnet(pl), pl->temps.T_magnet_ref);
}

double plant_T_magnet(const Plant *pl) {
    return pl->temps.T_magnet0 + pl->temps.T_magnet_drift * pl->time;
}

static double coil_R(const Plant *pl, int j) { return pl->R_of_T ? pl->R[j] : pl->params.R; }

/* the equal internal steps of at most h_max that integrate a sample h (at least one) */
static long plant_internal_steps(double h, double h_max) {
    double n = ceil(h / h_max * (1.0 - H_MAX_SLACK));
    return n < 1 ? 1 : (long)n;
}

int plant_step_error(const Plant *pl, double h, char *msg) {
    char a[32], b[32];
    if (h / pl->h_max > MAX_INTERNAL_STEPS) {
        snprintf(msg, MESSAGE_MAX, "communication step %s s would take more than 1e9 internal "
                 "steps of h_max = %s s", repr_double(h, a), repr_double(pl->h_max, b));
        return 1;
    }
    if (pl->loop_on && h * pl->loop.loop_rate > MAX_INTERNAL_STEPS) {
        snprintf(msg, MESSAGE_MAX, "communication step %s s would take more than 1e9 "
                 "current-loop periods (loop_rate = %s Hz)", repr_double(h, a),
                 repr_double(pl->loop.loop_rate, b));
        return 1;
    }
    return 0;
}

static void advance(Plant *pl, double h) {
    pl->time += h;
    if (pl->scaled) pl->s = kf_scale_now(pl);
}

/* the mover over h in internal steps of at most h_max */
static void step_mover(Plant *pl, const double cur[N_COILS], double h) {
    long n = plant_internal_steps(h, pl->h_max), k;
    for (k = 0; k < n; k++) mover_step(&pl->mover, cur, h / n);
}

/* Gamma(q) cur (wrench) and s Gamma(q)^T twist (emf) at the mover's state */
static void gamma_products(Plant *pl, const double cur[N_COILS], double wrench[6],
                           double emf[N_COILS]) {
    double gamma[6][N_COILS], twist[6];
    int k, j;
    wrench_model_matrix(&pl->mover.model, pl->mover.q, gamma);
    mover_twist(&pl->mover, twist);
    if (wrench)
        for (k = 0; k < 6; k++) {
            double s = 0.0;
            for (j = 0; j < N_COILS; j++) s += gamma[k][j] * cur[j];
            wrench[k] = s;
        }
    if (emf)
        for (j = 0; j < N_COILS; j++) {
            double s = 0.0;
            for (k = 0; k < 6; k++) s += gamma[k][j] * twist[k];
            emf[j] = pl->scaled ? pl->s * s : s;
        }
}

static void update_outputs(Plant *pl, const double i_prev[N_COILS], double h) {
    double emf[N_COILS];
    int j;
    mover_coil_outputs(&pl->mover, pl->wrench, emf);
    for (j = 0; j < N_COILS; j++) {
        double u = coil_R(pl, j) * pl->i[j] + (pl->scaled ? pl->s * emf[j] : emf[j]);
        if (pl->full) {
            int m;
            double s = 0.0;
            for (m = 0; m < N_COILS; m++) s += pl->Lfull[j][m] * (pl->i[m] - i_prev[m]);
            u += s / h;
        } else if (pl->coupled && !pl->loop_on) {
            int un = j / 3 * 3, k = j % 3, m;
            double s = 0.0;
            for (m = 0; m < 3; m++) {
                int d = k > m ? k - m : m - k;
                double l = d == 0 ? pl->L : d == 1 ? pl->M_adjacent : pl->M_outer;
                s += l * (pl->i[un + m] - i_prev[un + m]);
            }
            u += s / h;
        } else if (pl->L != 0) {
            u += pl->L * (pl->i[j] - i_prev[j]) / h;
        }
        pl->u[j] = u;
    }
}

int plant_init(Plant *pl, const MotorParams *p, const Body *body, const double q0[6],
               const PlantOptions *opt, char *msg) {
    double zeros[N_COILS] = {0};
    const ThermalOptions *t = &opt->temps;
    int j, loop_on;
    if (!(isfinite(opt->inductance) && opt->inductance >= 0)) {
        char r[32];
        snprintf(msg, MESSAGE_MAX, "parameter L_coil = %s must be a finite number >= 0",
                 repr_double(opt->inductance, r));
        return 1;
    }
    loop_on = strcmp(opt->amplifier, "current_loop") == 0;
    if (!loop_on && strcmp(opt->amplifier, "ideal") != 0) {
        snprintf(msg, MESSAGE_MAX, "parameter amplifier = '%s' must be one of ideal, "
                 "current_loop", opt->amplifier);
        return 1;
    }
    if (check_thermal_options(t, msg)) return 1;
    if (!(opt->h_max > 0)) {
        char r[32];
        snprintf(msg, MESSAGE_MAX, "parameter h_max = %s must be a number > 0 (the longest "
                 "internal step)", repr_double(opt->h_max, r));
        return 1;
    }
    memset(pl, 0, sizeof *pl);
    pl->params = *p;
    pl->h_max = opt->h_max;
    if (mover_init(&pl->mover, p, body, q0, opt->n_sub, msg)) return 1;
    pl->L = opt->inductance;
    if (error_stream_init(&pl->amp, opt->amp_err, opt->amp_dist, opt->seed,
                          opt->amp_per_coil ? N_COILS : 1, STREAM_AMPLIFIER, msg))
        return 1;
    pl->temps = *t;
    pl->R_of_T = t->enabled || t->T_coil0 != T_REF;
    for (j = 0; j < N_COILS; j++) {
        pl->T[j] = t->T_coil0;
        pl->R[j] = pl->R_of_T ? resistance_at(p->R, t->alpha_R, pl->T[j]) : p->R;
    }
    pl->scaled = t->beta_Kf != 0 && (t->T_magnet0 != t->T_magnet_ref || t->T_magnet_drift != 0);
    pl->time = 0.0;
    pl->s = kf_scale_now(pl);
    pl->M_adjacent = opt->M_adjacent;
    pl->M_outer = opt->M_outer;
    pl->coupled = opt->M_adjacent != 0 || opt->M_outer != 0 || opt->M_units;
    pl->loop_on = loop_on;
    if (opt->M_units && !(pl->L > 0)) {
        snprintf(msg, MESSAGE_MAX, "parameter M_units = true needs L_coil > 0 (the coupling "
                 "between units is part of the coils' inductance)");
        return 1;
    }
    if (loop_on && current_loop_init(&pl->loop, pl->L, p->R, opt->M_adjacent, opt->M_outer,
                                     &opt->loop, opt->seed, msg))
        return 1;
    if (opt->M_units) {
        double coupling[N_COILS][N_COILS];
        unit_coupling(p, COUPLING_NR, COUPLING_NZ, coupling);
        if (loop_on) {
            if (current_loop_couple(&pl->loop, (const double (*)[N_COILS])coupling, msg))
                return 1;
        } else {
            inductance_matrix(pl->L, opt->M_adjacent, opt->M_outer,
                              (const double (*)[N_COILS])coupling, pl->Lfull);
            if (check_mover_inductance((const double (*)[N_COILS])pl->Lfull, msg)) return 1;
            pl->full = 1;
        }
    }
    update_outputs(pl, zeros, 1.0);
    return 0;
}

static void heat(Plant *pl, const double P[N_COILS], double h) {
    const ThermalOptions *t = &pl->temps;
    int j;
    for (j = 0; j < N_COILS; j++) {
        pl->T[j] = thermal_step(pl->T[j], P[j], t->T_mover, t->C_th, t->R_th, h);
        pl->R[j] = resistance_at(pl->params.R, t->alpha_R, pl->T[j]);
    }
}

/* the sample in loop periods dt; each period as one sample of dt (heating, K_f scale), so
 * that a sample of n periods equals n samples of one period */
static void step_loop(Plant *pl, const double i_cmd[N_COILS], double h) {
    CurrentLoop *cl = &pl->loop;
    int n = current_loop_substeps(cl, h), k, j;
    double dt = h / n, R[N_COILS], P[N_COILS], cur[N_COILS];
    for (k = 0; k < n; k++) {
        double emf[N_COILS], u[N_COILS], i_m[N_COILS];
        for (j = 0; j < N_COILS; j++) R[j] = coil_R(pl, j);
        gamma_products(pl, NULL, NULL, emf);
        current_loop_control(cl, i_cmd, dt, u);
        current_loop_coil_step(cl, u, emf, dt, R, i_m);
        for (j = 0; j < N_COILS; j++) {
            P[j] = R[j] * i_m[j] * i_m[j] * dt / dt;  /* its Joule energy / dt, as plant.py */
            cur[j] = pl->scaled ? pl->s * i_m[j] : i_m[j];
        }
        step_mover(pl, cur, dt);
        if (k == n - 1) {
            memcpy(pl->i, cl->i, sizeof pl->i);
            memcpy(pl->u, cl->u, sizeof pl->u);
            for (j = 0; j < N_COILS; j++) cur[j] = pl->scaled ? pl->s * pl->i[j] : pl->i[j];
            gamma_products(pl, cur, pl->wrench, NULL);
        }
        if (pl->temps.enabled) heat(pl, P, dt);
        advance(pl, dt);
    }
}

int plant_contact(const Plant *pl) {
    return pl->mover.contact || pl->mover.touchdowns != pl->touchdowns0;
}

/* the amplifier's error drawn once and the currents held over the sample; the mover, the
 * coil temperatures and the K_f scale advanced in internal steps of at most h_max */
void plant_step(Plant *pl, const double i_cmd[N_COILS], double h) {
    double i_prev[N_COILS], eps[N_COILS], cur[N_COILS], hs;
    long n, k;
    int j;
    pl->touchdowns0 = pl->mover.touchdowns;
    if (pl->loop_on) {
        step_loop(pl, i_cmd, h);
        return;
    }
    memcpy(i_prev, pl->i, sizeof i_prev);
    error_stream_draw(&pl->amp, eps);
    for (j = 0; j < N_COILS; j++) pl->i[j] = i_cmd[j] * (1.0 + eps[pl->amp.width > 1 ? j : 0]);
    n = plant_internal_steps(h, pl->h_max);
    hs = h / n;
    for (k = 0; k < n; k++) {
        for (j = 0; j < N_COILS; j++) cur[j] = pl->scaled ? pl->s * pl->i[j] : pl->i[j];
        mover_step(&pl->mover, cur, hs);
        if (k == n - 1) update_outputs(pl, i_prev, h);  /* before the last heating */
        if (pl->temps.enabled) {
            double P[N_COILS];
            for (j = 0; j < N_COILS; j++) P[j] = coil_R(pl, j) * pl->i[j] * pl->i[j];
            heat(pl, P, hs);
        }
        advance(pl, hs);
    }
}

int plant_domain_error(Plant *pl, char *msg) {
    const Mover *mv = &pl->mover;
    double foot[4][2], coils[N_OUTLINE][2], twist[6];
    double fx = mv->foot[0], fy = mv->foot[1];
    int n_foot = 1;
    foot[0][0] = 0.0; foot[0][1] = 0.0;       /* Body.corners of src/maglev/dynamics.py */
    if (fx != 0.0 || fy != 0.0) {
        n_foot = 4;
        foot[0][0] = fx;  foot[0][1] = fy;  foot[1][0] = -fx; foot[1][1] = fy;
        foot[2][0] = -fx; foot[2][1] = -fy; foot[3][0] = fx;  foot[3][1] = -fy;
    }
    domain_coil_outline(&pl->params, coils);
    mover_twist(mv, twist);
    return domain_state_error(&pl->params, mv->q, twist, n_foot, (const double (*)[2])foot,
                              (const double (*)[2])coils, msg);
}
