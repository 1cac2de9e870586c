/* Flat entry points into the plant's electrics and thermal options (models/native/src
 * electrics.c, thermal.c, plant.c) for tests/test_native_electrics.py. */
#include <string.h>

#include "electrics.h"
#include "plant.h"
#include "testapi.h"
#include "thermal.h"

#define N_OPT 24
#define N_OUT 57

/* opt: inductance amp_err per_coil seed n_sub M_adjacent M_outer loop_rate bandwidth U_max
 * gain_err offset_err noise_rms noise_bandwidth thermal alpha_R T_coil0 T_mover C_th R_th
 * beta_Kf T_magnet0 T_magnet_ref T_magnet_drift (N_OPT values) */
static void options_of(const double *opt, const char *dist, const char *amplifier,
                       PlantOptions *o) {
    plant_options_default(o);
    o->inductance = opt[0]; o->amp_err = opt[1]; o->amp_per_coil = (int)opt[2];
    o->seed = (long long)opt[3]; o->n_sub = (int)opt[4]; o->amp_dist = dist;
    o->amplifier = amplifier; o->M_adjacent = opt[5]; o->M_outer = opt[6];
    o->loop.loop_rate = opt[7]; o->loop.bandwidth = opt[8]; o->loop.U_max = opt[9];
    o->loop.gain_err = opt[10]; o->loop.offset_err = opt[11]; o->loop.noise_rms = opt[12];
    o->loop.noise_bandwidth = opt[13];
    o->temps.enabled = opt[14] != 0; o->temps.alpha_R = opt[15]; o->temps.T_coil0 = opt[16];
    o->temps.T_mover = opt[17]; o->temps.C_th = opt[18]; o->temps.R_th = opt[19];
    o->temps.beta_Kf = opt[20]; o->temps.T_magnet0 = opt[21]; o->temps.T_magnet_ref = opt[22];
    o->temps.T_magnet_drift = opt[23];
}

/* A plant run with every option; out per step: q(6) qd(6) u(12) i(12) wrench(6) contact
 * v_impact touchdowns T(12) = N_OUT values. */
API int t_plant_run_options(const double *p, const int *free_, double restitution,
                            const double *q0, const double *opt, const char *dist,
                            const char *amplifier, const double *currents, int n, double h,
                            double *out, char *msg) {
    MotorParams m = params_of(p);
    static Plant pl;
    Body b;
    PlantOptions o;
    int j, k;
    memset(&b, 0, sizeof b);
    b.m = m.m; b.g = m.g; b.inertia[0] = m.Ixx; b.inertia[1] = m.Iyy; b.inertia[2] = m.Izz;
    for (j = 0; j < 6; j++) b.free[j] = free_[j];
    b.restitution = restitution;
    options_of(opt, dist, amplifier, &o);
    if (plant_init(&pl, &m, &b, q0, &o, msg)) return 1;
    for (k = 0; k < n; k++) {
        double *r = out + k * N_OUT;
        plant_step(&pl, currents + k * 12, h);
        memcpy(r, pl.mover.q, 6 * sizeof(double));
        memcpy(r + 6, pl.mover.qd, 6 * sizeof(double));
        memcpy(r + 12, pl.u, 12 * sizeof(double));
        memcpy(r + 24, pl.i, 12 * sizeof(double));
        memcpy(r + 36, pl.wrench, 6 * sizeof(double));
        r[42] = pl.mover.contact; r[43] = pl.mover.v_impact; r[44] = pl.mover.touchdowns;
        memcpy(r + 45, pl.T, 12 * sizeof(double));
    }
    return 0;
}

/* the current loop alone on random inputs: per step k, i_cmd, emf, R (12 each) and dt;
 * out per step: u(12) i_m(12) i(12) noise(12) x(12) = 60 values; first the drawn gains and
 * offsets (24 values) */
API int t_current_loop(const double *lopt, double L, double R20, double M_adjacent,
                       double M_outer, long long seed, const double *i_cmd,
                       const double *emf, const double *R, const double *dt, int n,
                       double *out, char *msg) {
    static CurrentLoop cl;
    LoopOptions o;
    int k;
    o.loop_rate = lopt[0]; o.bandwidth = lopt[1]; o.U_max = lopt[2]; o.gain_err = lopt[3];
    o.offset_err = lopt[4]; o.noise_rms = lopt[5]; o.noise_bandwidth = lopt[6];
    if (current_loop_init(&cl, L, R20, M_adjacent, M_outer, &o, seed, msg)) return 1;
    memcpy(out, cl.gain, 12 * sizeof(double));
    memcpy(out + 12, cl.offset, 12 * sizeof(double));
    out += 24;
    for (k = 0; k < n; k++) {
        double *r = out + k * 60;
        current_loop_control(&cl, i_cmd + 12 * k, dt[k], r);
        current_loop_coil_step(&cl, r, emf + 12 * k, dt[k], R + 12 * k, r + 12);
        memcpy(r + 24, cl.i, 12 * sizeof(double));
        memcpy(r + 36, cl.noise, 12 * sizeof(double));
        memcpy(r + 48, cl.x, 12 * sizeof(double));
    }
    return 0;
}

API int t_check_loop(const double *lopt, double L, double M_adjacent, double M_outer,
                     char *msg) {
    LoopOptions o;
    o.loop_rate = lopt[0]; o.bandwidth = lopt[1]; o.U_max = lopt[2]; o.gain_err = lopt[3];
    o.offset_err = lopt[4]; o.noise_rms = lopt[5]; o.noise_bandwidth = lopt[6];
    return check_loop_options(L, M_adjacent, M_outer, &o, msg);
}

/* thermal functions on n random inputs: in (n, 7) = T P T_mover C_th R_th h alpha;
 * out (n, 3) = thermal_step, resistance_at(2.65, alpha, T), kf_scale(-alpha/3, T, 300) */
API void t_thermal(const double *in, int n, double *out) {
    int k;
    for (k = 0; k < n; k++) {
        const double *a = in + 7 * k;
        out[3 * k] = thermal_step(a[0], a[1], a[2], a[3], a[4], a[5]);
        out[3 * k + 1] = resistance_at(2.65, a[6], a[0]);
        out[3 * k + 2] = kf_scale(-a[6] / 3, a[0], 300.0);
    }
}
