#include "power.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "message.h"
#include "params.h"

void lift_power(const double u[N_LIFT], const double i[N_LIFT], double R_hat, double out[3]) {
    double P_elec = 0.0, ii = 0.0;
    int j;
    for (j = 0; j < N_LIFT; j++) {
        P_elec += u[j] * i[j];
        ii += i[j] * i[j];
    }
    out[2] = R_hat * ii;
    out[1] = P_elec;
    out[0] = P_elec - out[2];
}

/* ADC quantisation to multiples of lsb (0: none); ties to even, as numpy.round */
double quantise(double x, double lsb) { return lsb <= 0 ? x : nearbyint(x / lsb) * lsb; }

int power_meter_init(PowerMeter *pm, const MeterOptions *o, char *msg) {
    const char *names[] = {"R_hat", "power_err", "sigma_u", "sigma_i", "lsb_u", "lsb_i"};
    const double vals[] = {o->R_hat, o->power_err, o->sigma_u, o->sigma_i, o->lsb_u, o->lsb_i};
    int model, j;
    if (strcmp(o->model, "none") == 0) model = METER_NONE;
    else if (strcmp(o->model, "paper") == 0) model = METER_PAPER;
    else if (strcmp(o->model, "sensor") == 0) model = METER_SENSOR;
    else {
        snprintf(msg, MESSAGE_MAX, "error model '%s' is not one of none, paper, sensor",
                 o->model);
        return 1;
    }
    for (j = 0; j < 6; j++)
        if (check_non_negative(names[j], vals[j], msg)) return 1;
    if (o->window < 1) {
        snprintf(msg, MESSAGE_MAX, "parameter window = %d must be >= 1", o->window);
        return 1;
    }
    if (o->window > WINDOW_MAX) {
        snprintf(msg, MESSAGE_MAX, "parameter window = %d must be <= %d (the native "
                 "flavour's longest moving average)", o->window, WINDOW_MAX);
        return 1;
    }
    memset(pm, 0, sizeof *pm);
    pm->R_hat = o->R_hat;
    pm->model = model;
    pm->window = o->window;
    pm->lsb_u = o->lsb_u;
    pm->lsb_i = o->lsb_i;
    error_stream_init(&pm->rel, model == METER_PAPER ? o->power_err : 0.0, "uniform", o->seed, 1,
                      STREAM_POWER, msg);
    error_stream_init(&pm->noise_u, model == METER_SENSOR ? o->sigma_u : 0.0, "gaussian",
                      o->seed, N_LIFT, STREAM_NOISE_U, msg);
    error_stream_init(&pm->noise_i, model == METER_SENSOR ? o->sigma_i : 0.0, "gaussian",
                      o->seed, N_LIFT, STREAM_NOISE_I, msg);
    return 0;
}

void power_meter_measure(PowerMeter *pm, const double u_in[N_LIFT], const double i_in[N_LIFT],
                         double out[3]) {
    double u[N_LIFT], i[N_LIFT];
    int j, k;
    memcpy(u, u_in, sizeof u);
    memcpy(i, i_in, sizeof i);
    if (pm->model == METER_SENSOR) {
        double nu[N_LIFT], ni[N_LIFT];
        error_stream_draw(&pm->noise_u, nu);
        error_stream_draw(&pm->noise_i, ni);
        for (j = 0; j < N_LIFT; j++) {
            u[j] = quantise(u[j] + nu[j], pm->lsb_u);
            i[j] = quantise(i[j] + ni[j], pm->lsb_i);
        }
    }
    lift_power(u, i, pm->R_hat, out);
    if (pm->model == METER_PAPER) {
        double eps;
        error_stream_draw(&pm->rel, &eps);
        out[0] *= 1.0 + eps;
    }
    if (pm->window > 1) {
        int n, start;
        for (k = 0; k < 3; k++) pm->hist[pm->head][k] = out[k];
        pm->head = (pm->head + 1) % pm->window;
        if (pm->count < pm->window) pm->count++;
        n = pm->count;
        start = (pm->head - n + pm->window) % pm->window;   /* the oldest kept */
        for (k = 0; k < 3; k++) {
            double s = 0.0;
            for (j = 0; j < n; j++) s += pm->hist[(start + j) % pm->window][k];
            out[k] = s / n;
        }
    }
}
