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

/* sum_j i_j (i_j - i_prev_j) / h, in channel order (power.py: inductive_power) */
double inductive_power(const double i[N_LIFT], const double i_prev[N_LIFT], double h) {
    double s = 0.0;
    int j;
    for (j = 0; j < N_LIFT; j++) s += i[j] * ((i[j] - i_prev[j]) / h);
    return s;
}

/* ADC quantisation to multiples of lsb (0: none); ties to even, as numpy.round */
double quantise(double x, double lsb) { return lsb <= 0 ? x : nearbyint(x / lsb) * lsb; }

double adc_lsb(int bits, double full_scale) { return 2.0 * full_scale / ldexp(1.0, bits); }

/* the nearest code (ties to even, as numpy.rint), clipped to -2^(bits-1) .. 2^(bits-1) - 1
 * (as numpy.clip), times lsb */
double adc_convert(double x, double lsb, int bits) {
    double top = ldexp(1.0, bits - 1), c = nearbyint(x / lsb);
    if (c < -top) c = -top;
    if (c > top - 1.0) c = top - 1.0;
    return c * lsb;
}

void adc_init(Adc *a, int bits, double full_scale, double noise_lsb, int samples,
              int64_t seed, uint32_t stream) {
    char unused[MESSAGE_MAX];
    a->bits = bits;
    a->samples = samples;
    a->lsb = adc_lsb(bits, full_scale);
    error_stream_init(&a->noise, noise_lsb * a->lsb, "gaussian", seed, N_LIFT, stream, unused);
}

/* the mean of `samples` conversions of the held x, each with its own input noise */
void adc_read(Adc *a, const double x[N_LIFT], double out[N_LIFT]) {
    double n[N_LIFT];
    int j, k;
    error_stream_draw(&a->noise, n);
    for (j = 0; j < N_LIFT; j++) out[j] = adc_convert(x[j] + n[j], a->lsb, a->bits);
    for (k = 1; k < a->samples; k++) {
        error_stream_draw(&a->noise, n);
        for (j = 0; j < N_LIFT; j++) out[j] = out[j] + adc_convert(x[j] + n[j], a->lsb, a->bits);
    }
    for (j = 0; j < N_LIFT; j++) out[j] = out[j] / a->samples;
}

int reading_offsets_init(ReadingOffsets *ro, int n, double offset_u, double offset_i,
                         double offset_u_common, int64_t seed, uint32_t stream, char *msg) {
    ErrorStream st;
    double r[24];
    int j;
    if (check_non_negative("offset_u", offset_u, msg) ||
        check_non_negative("offset_i", offset_i, msg) ||
        check_finite("offset_u_common", offset_u_common, msg))
        return 1;
    memset(ro, 0, sizeof *ro);
    if (offset_u == 0.0 && offset_i == 0.0 && offset_u_common == 0.0) return 0;
    if (error_stream_init(&st, 1.0, "uniform", seed, 2 * n, stream, msg)) return 1;
    error_stream_draw(&st, r);
    for (j = 0; j < n; j++) {
        ro->u[j] = offset_u * r[j] + offset_u_common;
        ro->i[j] = offset_i * r[n + j];
    }
    ro->on = 1;
    return 0;
}

void reading_offsets_apply(const ReadingOffsets *ro, int n, double *u, double *i) {
    int j;
    if (!ro->on) return;
    for (j = 0; j < n; j++) {
        u[j] += ro->u[j];
        i[j] += ro->i[j];
    }
}

/* power.py: SENSING, OFFSETS, and dt = PAPER_SCENARIO.dt (tests/test_native_sensing.py
 * holds them equal) */
const SensingOptions SENSING_DEFAULTS = {0.0, 16, 16, 25.0, 5.0, 0.0, 0.0, 1, 1e-5,
                                         0.0, 0.0, 0.0};

static int check_int_range(const char *name, int v, int hi, char *msg) {
    if (v >= 1 && v <= hi) return 0;
    snprintf(msg, MESSAGE_MAX, "parameter %s = %d must be an integer in [1, %d]", name, v, hi);
    return 1;
}

/* the order and wording of power.py: check_sensing */
static int check_sensing(const SensingOptions *s, char *msg) {
    const char *nn_names[] = {"L_hat", "adc_noise_u", "adc_noise_i"};
    const double nn[] = {s->L_hat, s->adc_noise_u, s->adc_noise_i};
    const char *pos_names[] = {"adc_fs_u", "adc_fs_i", "dt"};
    const double pos[] = {s->adc_fs_u, s->adc_fs_i, s->dt};
    int j;
    for (j = 0; j < 3; j++)
        if (check_non_negative(nn_names[j], nn[j], msg)) return 1;
    for (j = 0; j < 3; j++)
        if (check_positive(pos_names[j], pos[j], msg)) return 1;
    return check_int_range("adc_bits_u", s->adc_bits_u, ADC_BITS_MAX, msg) ||
           check_int_range("adc_bits_i", s->adc_bits_i, ADC_BITS_MAX, msg) ||
           check_int_range("adc_samples", s->adc_samples, ADC_SAMPLES_MAX, msg);
}

int power_meter_init(PowerMeter *pm, const MeterOptions *o, char *msg) {
    return power_meter_init_sensing(pm, o, &SENSING_DEFAULTS, msg);
}

int power_meter_init_sensing(PowerMeter *pm, const MeterOptions *o, const SensingOptions *so,
                             char *msg) {
    const char *names[] = {"R_hat", "power_err", "sigma_u", "sigma_i", "lsb_u", "lsb_i"};
    const double vals[] = {o->R_hat, o->power_err, o->sigma_u, o->sigma_i, o->lsb_u, o->lsb_i};
    int model, j;
    if (strcmp(o->model, "none") == 0) model = METER_NONE;
    else if (strcmp(o->model, "paper") == 0) model = METER_PAPER;
    else if (strcmp(o->model, "sensor") == 0) model = METER_SENSOR;
    else if (strcmp(o->model, "adc") == 0) model = METER_ADC;
    else {
        snprintf(msg, MESSAGE_MAX, "error model '%s' is not one of none, paper, sensor, adc",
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
    if (check_sensing(so, msg)) return 1;
    memset(pm, 0, sizeof *pm);
    if (reading_offsets_init(&pm->offsets, N_LIFT, so->offset_u, so->offset_i,
                             so->offset_u_common, o->seed, STREAM_POWER_OFFSET, msg))
        return 1;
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
    pm->L_hat = so->L_hat;
    pm->dt = so->dt;
    if (model == METER_ADC) {
        adc_init(&pm->adc_u, so->adc_bits_u, so->adc_fs_u, so->adc_noise_u, so->adc_samples,
                 o->seed, STREAM_ADC_U);
        adc_init(&pm->adc_i, so->adc_bits_i, so->adc_fs_i, so->adc_noise_i, so->adc_samples,
                 o->seed, STREAM_ADC_I);
    }
    return 0;
}

void power_meter_measure(PowerMeter *pm, const double u[N_LIFT], const double i[N_LIFT],
                         double out[3]) {
    power_meter_measure_h(pm, u, i, pm->dt, out);
}

void power_meter_measure_h(PowerMeter *pm, const double u_in[N_LIFT],
                           const double i_in[N_LIFT], double h, double out[3]) {
    double u[N_LIFT], i[N_LIFT];
    int j, k;
    memcpy(u, u_in, sizeof u);
    memcpy(i, i_in, sizeof i);
    reading_offsets_apply(&pm->offsets, N_LIFT, u, i);
    if (pm->model == METER_SENSOR) {
        double nu[N_LIFT], ni[N_LIFT];
        error_stream_draw(&pm->noise_u, nu);
        error_stream_draw(&pm->noise_i, ni);
        for (j = 0; j < N_LIFT; j++) {
            u[j] = quantise(u[j] + nu[j], pm->lsb_u);
            i[j] = quantise(i[j] + ni[j], pm->lsb_i);
        }
    } else if (pm->model == METER_ADC) {
        double x[N_LIFT], y[N_LIFT];
        memcpy(x, u, sizeof x);
        memcpy(y, i, sizeof y);
        adc_read(&pm->adc_u, x, u);
        adc_read(&pm->adc_i, y, i);
    }
    lift_power(u, i, pm->R_hat, out);
    if (pm->L_hat != 0) {
        if (pm->have_prev)   /* the first sample has no di/dt: 0 */
            out[0] = out[0] - pm->L_hat * inductive_power(i, pm->i_prev, h);
        memcpy(pm->i_prev, i, sizeof i);
        pm->have_prev = 1;
    }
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
