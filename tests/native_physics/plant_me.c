/* The Model Exchange plant (models/native/src/plant_me.c) driven by a fixed-step RK4 with an
 * event update after every step: the same driver as tests/test_plant_me.py writes in Python,
 * so that C and Python are compared operation for operation. */
#include <string.h>

#include "plant_me.h"
#include "testapi.h"

/* opt = (amp_err, per_coil, seed, thermal, C_th, sample, T_magnet0, T_magnet_drift,
 * current_loop, L_coil, gain_err, offset_err, noise_rms, M_adjacent, M_units, loop_rate),
 * free[6],
 * restitution, q0[6]; currents (n, 12), one row per step of h; out per step: x (36),
 * resting, v_impact, indicators (2), u (12), i (12), wrench (6) = ME_ROW values. */
#define ME_ROW (N_STATES + 34)
API int t_plant_me_run(const double *p, const int *free_, double restitution, const double *q0,
                       const double *opt, const double *currents, int n, double h,
                       double *out, char *msg) {
    MotorParams m = params_of(p);
    static PlantME me;
    static Plant pl;     /* 10 MB: not on the stack */
    Body b;
    PlantOptions o;
    int j, k, s;
    b.m = m.m; b.g = m.g; b.inertia[0] = m.Ixx; b.inertia[1] = m.Iyy; b.inertia[2] = m.Izz;
    for (j = 0; j < 6; j++) b.free[j] = free_[j];
    b.restitution = restitution;
    plant_options_default(&o);
    o.amp_err = opt[0]; o.amp_per_coil = (int)opt[1]; o.seed = (long long)opt[2];
    o.temps.enabled = opt[3] != 0; o.temps.C_th = opt[4];
    o.temps.T_magnet0 = opt[6]; o.temps.T_magnet_drift = opt[7];
    if (opt[8] != 0) o.amplifier = "current_loop";
    o.inductance = opt[9]; o.loop.gain_err = opt[10]; o.loop.offset_err = opt[11];
    o.loop.noise_rms = opt[12]; o.M_adjacent = opt[13]; o.M_units = opt[14] != 0;
    o.loop.loop_rate = opt[15];
    if (plant_init(&pl, &m, &b, q0, &o, msg) || plant_me_init(&me, &pl, opt[5], msg))
        return 1;
    memcpy(me.i_cmd, currents, sizeof me.i_cmd);
    plant_me_event_update(&me, &pl);
    for (k = 0; k < n; k++) {
        double *r = out + k * ME_ROW, x0[N_STATES], kk[4][N_STATES], t0 = me.time, pose[6],
               twist[6];
        static const double c[3] = {0.5, 0.5, 1.0};
        memcpy(me.i_cmd, currents + 12 * k, sizeof me.i_cmd);
        memcpy(x0, me.x, sizeof x0);
        plant_me_derivatives(&me, &pl, kk[0]);
        for (s = 1; s < 4; s++) {
            for (j = 0; j < N_STATES; j++) me.x[j] = x0[j] + (c[s - 1] * h) * kk[s - 1][j];
            me.time = t0 + c[s - 1] * h;
            plant_me_derivatives(&me, &pl, kk[s]);
        }
        for (j = 0; j < N_STATES; j++)
            me.x[j] = x0[j] + (h / 6) * (kk[0][j] + 2 * kk[1][j] + 2 * kk[2][j] + kk[3][j]);
        me.time = (k + 1) * h;
        if (k + 1 < n) memcpy(me.i_cmd, currents + 12 * (k + 1), sizeof me.i_cmd);
        plant_me_event_update(&me, &pl);     /* with the inputs at the event's time */
        memcpy(r, me.x, sizeof me.x);
        r[N_STATES] = me.resting; r[N_STATES + 1] = me.v_impact;
        plant_me_indicators(&me, &pl, r + N_STATES + 2);
        plant_me_outputs(&me, &pl, pose, twist, r + N_STATES + 4, r + N_STATES + 16,
                         r + N_STATES + 28);
    }
    return 0;
}
