/* Mechanical output power from the lift coils' terminal quantities (Eqs 20-25) and the
 * measurement's error models (mirrors src/maglev/power.py). */
#ifndef POWER_H
#define POWER_H

#include "names.h"
#include "constants.h"   /* the values shared with src/maglev */

#include <stdint.h>

#include "noise.h"

#define N_LIFT 6          /* coils A1..A3, C1..C3 */
#define WINDOW_MAX 4096   /* longest moving average */

enum { METER_NONE, METER_PAPER, METER_SENSOR, METER_ADC };

/* one ADC per channel group (power.py: Adc) */
typedef struct {
    int bits, samples;
    double lsb;
    ErrorStream noise;   /* N_LIFT channels per draw, standard deviation noise_lsb lsb */
} Adc;

/* constant offsets of n <= 12 u and i readings (power.py: reading_offsets) */
typedef struct {
    int on;                        /* 0: all offsets 0, the readings untouched */
    double u[12], i[12];
} ReadingOffsets;

/* offset_u (2 r_j - 1) + offset_u_common on u_j, offset_i (2 r_{n+j} - 1) on i_j, the r one
 * draw of 2 n uniforms of the stream; 0 ok, else 1 with the message naming the parameter */
int reading_offsets_init(ReadingOffsets *ro, int n, double offset_u, double offset_i,
                         double offset_u_common, int64_t seed, uint32_t stream, char *msg);
/* u_j += ro->u[j], i_j += ro->i[j] (nothing when off) */
void reading_offsets_apply(const ReadingOffsets *ro, int n, double *u, double *i);

typedef struct {
    double R_hat, lsb_u, lsb_i, L_hat, dt;
    ReadingOffsets offsets;
    int model, window, count, head, have_prev;
    ErrorStream rel, noise_u, noise_i;
    Adc adc_u, adc_i;
    double i_prev[N_LIFT];        /* the last measured currents (L_hat > 0) */
    double hist[WINDOW_MAX][3];   /* ring of the last `window` (P_z, P_elec, P_R) */
} PowerMeter;

/* (P_z, P_elec, P_R) [W] for voltages u and currents i of the lift coils */
void lift_power(const double u[N_LIFT], const double i[N_LIFT], double R_hat, double out[3]);
/* sum_j i_j (i_j - i_prev_j) / h, in channel order */
double inductive_power(const double i[N_LIFT], const double i_prev[N_LIFT], double h);
double quantise(double x, double lsb);
double adc_lsb(int bits, double full_scale);          /* 2 FS / 2^bits */
double adc_convert(double x, double lsb, int bits);   /* nearest code, clipped, times lsb */
void adc_init(Adc *a, int bits, double full_scale, double noise_lsb, int samples,
              int64_t seed, uint32_t stream);
void adc_read(Adc *a, const double x[N_LIFT], double out[N_LIFT]);

typedef struct {
    double R_hat, power_err, sigma_u, sigma_i, lsb_u, lsb_i;
    const char *model;   /* none | paper | sensor | adc */
    int window;
    int64_t seed;
} MeterOptions;

/* The sensing options (power.py: SENSING, and the sample period dt for di/dt when
 * power_meter_measure is given none) */
typedef struct {
    double L_hat;
    int adc_bits_u, adc_bits_i;
    double adc_fs_u, adc_fs_i, adc_noise_u, adc_noise_i;
    int adc_samples;
    double dt;
    double offset_u, offset_i, offset_u_common;   /* reading offsets (power.py: OFFSETS) */
} SensingOptions;

extern const SensingOptions SENSING_DEFAULTS;

/* 0 ok, else non-zero with a message naming the parameter */
int power_meter_init(PowerMeter *pm, const MeterOptions *opt, char *msg);   /* SENSING_DEFAULTS */
int power_meter_init_sensing(PowerMeter *pm, const MeterOptions *opt,
                             const SensingOptions *sensing, char *msg);
/* one sample; di/dt over the sample period h (power_meter_measure: h = dt) */
void power_meter_measure_h(PowerMeter *pm, const double u[N_LIFT], const double i[N_LIFT],
                           double h, double out[3]);
void power_meter_measure(PowerMeter *pm, const double u[N_LIFT], const double i[N_LIFT],
                         double out[3]);

#endif
