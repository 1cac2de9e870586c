/* Flat entry points into the estimator's sensing options (models/native/src/power.c) for
 * tests/test_native_sensing.py: the ADC, the L_hat term and whole meter runs. */
#include <string.h>

#include "message.h"
#include "power.h"
#include "testapi.h"

/* s = (L_hat, adc_bits_u, adc_bits_i, adc_fs_u, adc_fs_i, adc_noise_u, adc_noise_i,
 * adc_samples, dt, offset_u, offset_i, offset_u_common) */
static SensingOptions sensing_of(const double *s) {
    SensingOptions o;
    o.L_hat = s[0]; o.adc_bits_u = (int)s[1]; o.adc_bits_i = (int)s[2]; o.adc_fs_u = s[3];
    o.adc_fs_i = s[4]; o.adc_noise_u = s[5]; o.adc_noise_i = s[6]; o.adc_samples = (int)s[7];
    o.dt = s[8]; o.offset_u = s[9]; o.offset_i = s[10]; o.offset_u_common = s[11];
    return o;
}

API void t_sensing_defaults(double *s) {
    const SensingOptions *d = &SENSING_DEFAULTS;
    s[0] = d->L_hat; s[1] = d->adc_bits_u; s[2] = d->adc_bits_i; s[3] = d->adc_fs_u;
    s[4] = d->adc_fs_i; s[5] = d->adc_noise_u; s[6] = d->adc_noise_i; s[7] = d->adc_samples;
    s[8] = d->dt; s[9] = d->offset_u; s[10] = d->offset_i; s[11] = d->offset_u_common;
}

/* the offsets of n channels (u then i: out 2 n); 0 ok, else 1 with the refusal in msg */
API int t_reading_offsets(int n, double offset_u, double offset_i, double offset_u_common,
                          long long seed, unsigned stream, double *out, char *msg) {
    ReadingOffsets ro;
    double u[12] = {0}, i[12] = {0};
    int j;
    if (reading_offsets_init(&ro, n, offset_u, offset_i, offset_u_common, seed, stream, msg))
        return 1;
    reading_offsets_apply(&ro, n, u, i);
    for (j = 0; j < n; j++) {
        out[j] = u[j];
        out[n + j] = i[j];
    }
    return 0;
}

API void t_adc_convert(const double *x, int n, double lsb, int bits, double *out) {
    int k;
    for (k = 0; k < n; k++) out[k] = adc_convert(x[k], lsb, bits);
}

API double t_adc_lsb(int bits, double full_scale) { return adc_lsb(bits, full_scale); }

/* n readings of x (n, 6) by one ADC */
API void t_adc_read(int bits, double full_scale, double noise_lsb, int samples, long long seed,
                    unsigned stream, const double *x, int n, double *out) {
    static Adc a;
    int k;
    adc_init(&a, bits, full_scale, noise_lsb, samples, seed, stream);
    for (k = 0; k < n; k++) adc_read(&a, x + N_LIFT * k, out + N_LIFT * k);
}

API double t_inductive_power(const double *i, const double *i_prev, double h) {
    return inductive_power(i, i_prev, h);
}

/* opt = (R_hat, power_err, sigma_u, sigma_i, lsb_u, lsb_i, window, seed), s as above;
 * u, i (n, 6), h (n) sample periods (h[k] <= 0: the meter's dt); out (n, 3) */
API int t_sensing_meter_run(const double *opt, const double *s, const char *model,
                            const double *u, const double *i, const double *h, int n,
                            double *out, char *msg) {
    static PowerMeter pm;
    MeterOptions o;
    SensingOptions so = sensing_of(s);
    int k;
    o.R_hat = opt[0]; o.power_err = opt[1]; o.sigma_u = opt[2]; o.sigma_i = opt[3];
    o.lsb_u = opt[4]; o.lsb_i = opt[5]; o.window = (int)opt[6]; o.seed = (long long)opt[7];
    o.model = model;
    if (power_meter_init_sensing(&pm, &o, &so, msg)) return 1;
    for (k = 0; k < n; k++) {
        if (h[k] > 0)
            power_meter_measure_h(&pm, u + N_LIFT * k, i + N_LIFT * k, h[k], out + 3 * k);
        else
            power_meter_measure(&pm, u + N_LIFT * k, i + N_LIFT * k, out + 3 * k);
    }
    return 0;
}
