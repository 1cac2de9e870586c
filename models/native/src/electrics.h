/* The current-loop amplifier: a discrete PI per coil on the coils' R-L with the mutual
 * inductances of a unit, supply limit with conditional-integration anti-windup, sensing
 * gain, offset and band-limited noise (mirrors CurrentLoop of src/maglev/electrics.py). */
#ifndef ELECTRICS_H
#define ELECTRICS_H

#include "names.h"
#include "constants.h"   /* the values shared with src/maglev */

#include <stdint.h>

#include "noise.h"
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
    /* with the coupling between units (M_units): one 12 x 12 system */
    int full;
    double Lfull[N_COILS][N_COILS], Afinv[N_COILS][N_COILS], Bf[N_COILS][N_COILS];
} CurrentLoop;

typedef struct {
    double loop_rate, bandwidth, U_max, gain_err, offset_err, noise_rms, noise_bandwidth;
} LoopOptions;

/* 0 ok, else non-zero with "parameter X = v must be ..." (the order of check_loop_options) */
int check_loop_options(double L, double M_adjacent, double M_outer, const LoopOptions *o,
                       char *msg);
int current_loop_init(CurrentLoop *cl, double L, double R20, double M_adjacent,
                      double M_outer, const LoopOptions *o, int64_t seed, char *msg);
/* the coupling between units (option M_units, mirrors electrics.unit_coupling): on a loop
 * just initialised, the mover's 12 x 12 matrix becomes the units' blocks plus coupling;
 * 0 ok, else 1 with the message of check_mover_inductance */
int current_loop_couple(CurrentLoop *cl, const double coupling[N_COILS][N_COILS], char *msg);
int current_loop_substeps(const CurrentLoop *cl, double h);
/* the PI's voltage for the next period from the current sensed now */
void current_loop_control(CurrentLoop *cl, const double i_cmd[N_COILS], double dt,
                          double u[N_COILS]);
/* the coils over dt with u and e held (trapezoidal rule); i_m: the period's mean current */
void current_loop_coil_step(CurrentLoop *cl, const double u[N_COILS],
                            const double emf[N_COILS], double dt, const double R[N_COILS],
                            double i_m[N_COILS]);

/* Lm^-1 of the loop's inductance matrix (Gauss-Jordan, `invert`), for current_rate */
void current_loop_inductance_inverse(const CurrentLoop *cl, double Linv[N_COILS][N_COILS]);
/* di/dt = Lm^-1 (u - e - R i): the coils' R-L equation current_loop_coil_step integrates by
 * the trapezoidal rule, as a right-hand side (the plant as Model Exchange, plant_me.c) */
void current_rate(const double Linv[N_COILS][N_COILS], const double i[N_COILS],
                  const double u[N_COILS], const double emf[N_COILS], const double R[N_COILS],
                  double di[N_COILS]);

/* mutual inductances between coils of different units [H] (0 within a unit) */
void unit_coupling(const MotorParams *p, int nr, int nz, double M[N_COILS][N_COILS]);
/* the unit blocks [[L, M1, M2], ...] plus the coupling (NULL: none) */
void inductance_matrix(double L, double M_adjacent, double M_outer,
                       const double coupling[N_COILS][N_COILS], double out[N_COILS][N_COILS]);
/* A^-1 by Gauss-Jordan with partial pivoting (n <= 12) */
void invert(int n, const double A[N_COILS][N_COILS], double inv[N_COILS][N_COILS]);
/* 0, or 1 with "parameter M_units = true: ... not positive definite" */
int check_mover_inductance(const double Lm[N_COILS][N_COILS], char *msg);

#endif
