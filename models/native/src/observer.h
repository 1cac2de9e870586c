/* Sensorless takeoff and landing by a search-coil flux observer (mirrors
 * src/maglev/observer.py expression by expression; see there and docs/observer.md). */
#ifndef OBSERVER_H
#define OBSERVER_H

#include "names.h"

#include <stdint.h>

#include "commutation.h"
#include "noise.h"

#include "constants.h"   /* the streams, ADC_BITS_MAX, G_ROLL.., the windows' constants */

typedef struct {
    double z_ce, m, g, tau, K_f0, K2, K3, x_hat, y_hat, R_nom;
    int identify;
    double T_rise, T_descent, z_approach, v_approach, f_bw, T_id, T_K, T_settle, T_hold;
    double ramp_start, ramp_rate, ramp_end, z_lift, t_contact, T_v, T_off, meas_err;
    int adc_bits;
    double adc_fs_u, adc_fs_i, adc_fs_search, adc_noise;
    int64_t seed;
    double i_max;              /* [A] limit of every coil's current (limits.h) */
    int attitude;              /* observe and control roll, pitch and yaw */
    double f_att, Ixx, Iyy, Izz, t_still;
    int identify_mass;         /* K_f0 and the mass from two windows in flight */
    double T_mass, T_correct;
    double offset_u, offset_i, T_cal;   /* per-channel offsets' half-widths; calibration */
    double L_nom, M_adjacent_nom, M_outer_nom;  /* assumed inductances (0: no L di/dt term) */
    double T_rate;             /* low-pass of the attitude rates (0: none) */
    int coil_thermal;          /* each coil's R from a thermal model (attitude) */
    double alpha_R, C_th, R_th, T_mover;
    double f_att_i;            /* attitude integrators' pole [Hz] (0: PD only) */
    int search_Ri;             /* the height's sum subtracts R_hat i on B and D */
    int search_weights;        /* its weights w_j + t of least reading noise */
} ObserverSettings;

/* the attitude patterns' flux linkages and EMFs (roll, pitch, yaw); LP: the patterns' L P
 * (inductive: their L di/dt taken off), e_f: e low-passed over T_rate */
typedef struct {
    double P[3][12], G[3], psi[3], e[3];
    int inductive;
    double LP[3][12], T_rate, e_f[3], i_prev[12];
} AttitudeObserver;

typedef struct {
    double k, K_hat, R_hat, Lambda, Lambda_prev, s;
    double w[12];
} FluxObserver;

typedef struct { double z0, v0, T, c3, c4, c5; } Quintic;

typedef struct {
    ObserverSettings s;
    double k, kp, kd, ki;
    double c[12], w[12];
    ErrorStream meas, adc_u, adc_i;
    int bits;
    double lsb_u, lsb_i, lsb[12], noise_u[12];
    FluxObserver obs;
    int phase, hop, identified, mode;
    double t0;
    Quintic traj;
    double z_a, xi;
    int n_still, armed;
    double F, F_rel, z_ref, v_ref, z, v, v_f, gain;
    int saturated;    /* the last command hit the current limit */
    double sums[4];   /* sum u i, sum i^2, sum i i_cmd, sum i_cmd^2 */
    double win[5];    /* in-flight window: Lambda at 0, d, N-d; A, B */
    int win_on, win_done, win_n, win_d, win_N;
    double win_s;     /* the window's start, into the rise */
    double t_q;       /* when z_hat first reached z_lift / 8 in the ramp (-1: not yet) */
    double i[12];
    double P[3][12], kp_a, kd_a, ki_a, J[3];   /* attitude patterns and loop gains */
    double att_xi[3];            /* the attitude errors' integrals (f_att_i) */
    double LP[3][12];            /* the patterns' L P (L_nom > 0) */
    AttitudeObserver att;
    double v_still;              /* the speed low-passed over T_v while idle */
    double m_hat, T_cur;         /* the mass the force assumes; the current rise's length */
    double mw[10];               /* mass window: Lambda at 0, d, nb - d, nb, ne - d, ne; A1, B1, A2, B2 */
    int mw_on, mw_done, mw_n, mw_d, mw_da, mw_nb, mw_ne;
    double mw_j;                 /* the planned jerk at the start's speed */
    int w3_on;
    double w3[4];                /* hover window: A, B, T, start speed */
    double off_u[12], off_i[12]; /* each reading's constant offset */
    double cal[24], cal_sum[24]; /* the offsets calibrated at rest (u, i) */
    int n_cal, n_cal_sum, calibrated;
    double x_pos, y_pos;         /* the commutation's (x, y) */
    /* the coils' thermal model: T_j = T_mover + T_dx E + D_j (observer.py) */
    double D[12], E, T_dx, th_sums[2], R_coil[12];
    int th_known;
    double theta[3], omega[3];   /* estimated roll, pitch, yaw [rad] and rates [rad/s] */
} ObserverLogic;

/* 0 ok, else non-zero with a message naming the parameter (the checks of check_settings) */
int observer_check(const ObserverSettings *s, char *msg);
void coil_weights(double x_hat, double y_hat, double tau, double c[12], double w[12]);
double d_current(const double i[12], const double c[12]);
void attitude_patterns(double x_hat, double y_hat, double tau, double P[3][12]);
double obs_adc_read(double x, double noise, double lsb, int bits);

/* z = -ln((3 K_hat - k Lambda) / 3 K_hat) / k for a flux linkage Lambda */
double flux_height(double Lambda, double K_hat, double k);
void flux_init(FluxObserver *o, double tau, double K_hat, double R_hat, const double w[12]);
void flux_update(FluxObserver *o, const double u[12], const double i[12], double h);
double flux_z_hat(const FluxObserver *o);
double flux_v_hat(const FluxObserver *o);

void quintic_init(Quintic *q, double z0, double v0, double z1, double v1, double T);
void quintic_at(const Quintic *q, double s, double out[3]);   /* z, v, a */
double quintic_jerk(const Quintic *q, double s);

int observer_init(ObserverLogic *lg, const ObserverSettings *s, char *msg);
/* the planar sensors' (x, y) from this sample on (x_hat, y_hat are the start values) */
void observer_set_position(ObserverLogic *lg, double x, double y);
void observer_reset(ObserverLogic *lg);
/* sample the inputs at t; returns the mode (0..3) that holds over the next sample */
int observer_update(ObserverLogic *lg, double t, const double u[12], const double i[12],
                    int levitate, double h);

#endif
