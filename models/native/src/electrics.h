/* The current-loop amplifier: a discrete PI per coil on the coils' R-L with the mutual
 * inductances of a unit, supply limit with conditional-integration anti-windup, sensing
 * gain, offset and band-limited noise (mirrors CurrentLoop of src/maglev/electrics.py). */
#ifndef ELECTRICS_H
#define ELECTRICS_H

#include <stdint.h>

#include "rng.h"
#include "wrench.h"

typedef struct {
    double L, M_adjacent, M_outer;    /* the unit's inductance matrix [H] */
    double loop_rate, Kp, Ki, U_max;
    double noise_rms, noise_bw;
    double gain[N_COILS], offset[N_COILS], noise[N_COILS];
    double x[N_COILS], i[N_COILS], u[N_COILS];
    ErrorStream white;
    int prepared, noise_prepared;
    double dt, R[N_COILS], Ainv[N_COILS][3], B[N_COILS][3];
    double noise_dt, a, b;
} CurrentLoop;

typedef struct {
    double loop_rate, bandwidth, U_max, gain_err, offset_err, noise_rms, noise_bandwidth;
} LoopOptions;

/* Kp = 2 pi f L_hat, Ki = 2 pi f R_hat */
void loop_gains(double L_hat, double R_hat, double bandwidth, double *Kp, double *Ki);
/* 0 ok, else non-zero with "parameter X = v must be ..." (the order of check_loop_options) */
int check_loop_options(double L, double M_adjacent, double M_outer, const LoopOptions *o,
                       char *msg);
int current_loop_init(CurrentLoop *cl, double L, double R20, double M_adjacent,
                      double M_outer, const LoopOptions *o, int64_t seed, char *msg);
int current_loop_substeps(const CurrentLoop *cl, double h);
/* the PI's voltage for the next period from the current sensed now */
void current_loop_control(CurrentLoop *cl, const double i_cmd[N_COILS], double dt,
                          double u[N_COILS]);
/* the coils over dt with u and e held (trapezoidal rule); i_m: the period's mean current */
void current_loop_coil_step(CurrentLoop *cl, const double u[N_COILS],
                            const double emf[N_COILS], double dt, const double R[N_COILS],
                            double i_m[N_COILS]);

#endif
