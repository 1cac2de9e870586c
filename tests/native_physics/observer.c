/* Flat entry points into the observer-based controller (models/native/src/observer.c) for
 * tests/test_observer.py: the whole logic driven by recorded inputs, step after step. */
#include <string.h>

#include "message.h"
#include "observer.h"
#include "testapi.h"

/* p: the fields of maglev.observer.ObserverSettings in their order (identify, seed as
 * numbers) */
static ObserverSettings settings_of(const double *p) {
    ObserverSettings s;
    s.z_ce = p[0]; s.m = p[1]; s.g = p[2]; s.tau = p[3]; s.K_f0 = p[4]; s.K2 = p[5];
    s.K3 = p[6]; s.x_hat = p[7]; s.y_hat = p[8]; s.R_nom = p[9]; s.identify = p[10] != 0;
    s.T_rise = p[11]; s.T_descent = p[12]; s.z_approach = p[13]; s.v_approach = p[14];
    s.f_bw = p[15]; s.T_id = p[16]; s.T_K = p[17]; s.T_settle = p[18]; s.T_hold = p[19];
    s.ramp_start = p[20]; s.ramp_rate = p[21]; s.ramp_end = p[22]; s.z_lift = p[23];
    s.t_contact = p[24]; s.T_v = p[25]; s.T_off = p[26]; s.meas_err = p[27];
    s.adc_bits = (int)p[28]; s.adc_fs_u = p[29]; s.adc_fs_i = p[30]; s.adc_fs_search = p[31];
    s.adc_noise = p[32]; s.seed = (int64_t)p[33]; s.i_max = p[34];
    s.attitude = p[35] != 0; s.f_att = p[36]; s.Ixx = p[37]; s.Iyy = p[38]; s.Izz = p[39];
    s.t_still = p[40]; s.identify_mass = p[41] != 0; s.T_mass = p[42]; s.T_correct = p[43];
    s.offset_u = p[44]; s.offset_i = p[45]; s.T_cal = p[46];
    s.L_nom = p[47]; s.M_adjacent_nom = p[48]; s.M_outer_nom = p[49]; s.T_rate = p[50];
    s.coil_thermal = p[51] != 0; s.alpha_R = p[52]; s.C_th = p[53]; s.R_th = p[54];
    s.T_mover = p[55]; s.f_att_i = p[56]; s.search_Ri = p[57] != 0;
    s.search_weights = p[58] != 0;
    return s;
}

/* 0 ok, else 1 with the refusal in msg (MESSAGE_MAX bytes) */
API int t_observer_check(const double *p, char *msg) {
    ObserverSettings s = settings_of(p);
    return observer_check(&s, msg);
}

/* n samples: times t, inputs u, i (n x 12), levitate, the sensors' (x, y) (n x 2, or NULL:
 * none); out (n x 20): mode, phase, z_hat, v_hat, F, K_hat, R_hat, z_ref, the 12 currents */
API int t_observer_run(const double *p, int n, const double *t, const double *u,
                       const double *i, const int *lev, const double *xy, double h,
                       double *out, char *msg) {
    static ObserverLogic lg;
    ObserverSettings s = settings_of(p);
    int k, j;
    if (observer_init(&lg, &s, msg)) return 1;
    for (k = 0; k < n; k++) {
        double *o = out + 20 * k;
        if (xy) observer_set_position(&lg, xy[2 * k], xy[2 * k + 1]);
        o[0] = observer_update(&lg, t[k], u + 12 * k, i + 12 * k, lev[k], h);
        o[1] = lg.phase; o[2] = lg.z; o[3] = lg.v; o[4] = lg.F; o[5] = lg.obs.K_hat;
        o[6] = lg.obs.R_hat; o[7] = lg.z_ref;
        for (j = 0; j < 12; j++) o[8 + j] = lg.i[j];
    }
    return 0;
}

API void t_coil_weights(double x_hat, double y_hat, double tau, double *c, double *w) {
    coil_weights(x_hat, y_hat, tau, c, w);
}

API void t_quintic(double z0, double v0, double z1, double v1, double T, const double *s,
                   int n, double *out) {
    Quintic q;
    int k;
    quintic_init(&q, z0, v0, z1, v1, T);
    for (k = 0; k < n; k++) quintic_at(&q, s[k], out + 3 * k);
}
