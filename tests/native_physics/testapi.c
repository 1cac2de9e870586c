/* Flat entry points into the native physics (models/native/src) for the equality tests
 * against src/maglev: arrays and numbers in, arrays out (called with ctypes). */
#include <string.h>

#include "controller.h"
#include "message.h"
#include "plant.h"
#include "power.h"
#include "testapi.h"

MotorParams params_of(const double *p) {
    MotorParams m;
    m.tau = p[0]; m.K_f0 = p[1]; m.K2 = p[2]; m.K3 = p[3]; m.m = p[4]; m.g = p[5];
    m.R = p[6]; m.n_turns = (int)p[7]; m.h_coil = p[8]; m.L_side = p[9]; m.c_bundle = p[10];
    m.side_spacing = p[11]; m.Y0 = p[12]; m.X0 = p[13]; m.Ixx = p[14]; m.Iyy = p[15];
    m.Izz = p[16]; m.field_model = (int)p[17]; m.halbach_order = (int)p[18];
    m.coil_model = (int)p[19];
    return m;
}

API int t_params_check(const double *p, char *msg) {
    MotorParams m = params_of(p);
    return motor_params_check(&m, msg);
}

API double t_B0(const double *p) {
    MotorParams m = params_of(p);
    return motor_B0(&m);
}

/* G (2, 6, 12) complex as re/im pairs: out[((m*6 + k)*12 + j)*2 + {0, 1}] */
API void t_wrench_basis(const double *p, const double *attitude, double *out) {
    MotorParams m = params_of(p);
    static Geometry geo;
    cplx G[2][6][N_COILS];
    double R[3][3];
    int a, k, j;
    geometry_init(&geo, &m);
    rotation(attitude[0], attitude[1], attitude[2], R);
    wrench_basis(&geo, R, G);
    for (a = 0; a < 2; a++)
        for (k = 0; k < 6; k++)
            for (j = 0; j < N_COILS; j++) {
                out[((a * 6 + k) * N_COILS + j) * 2] = G[a][k][j].re;
                out[((a * 6 + k) * N_COILS + j) * 2 + 1] = G[a][k][j].im;
            }
}

API void t_wrench_matrix(const double *p, const double *pose, double *gamma) {
    MotorParams m = params_of(p);
    static WrenchModel wm;
    wrench_model_init(&wm, &m);
    wrench_model_matrix(&wm, pose, (double (*)[N_COILS])gamma);
}

API void t_rng_raw(long long seed, unsigned stream, int n, unsigned long long *out) {
    Sfc64 g;
    int j;
    sfc64_seed(&g, seed, stream);
    for (j = 0; j < n; j++) out[j] = sfc64_next(&g);
}

API int t_error_stream(double size, const char *dist, long long seed, int width,
                       unsigned stream, int n, double *out, char *msg) {
    ErrorStream s;
    int j;
    if (error_stream_init(&s, size, dist, seed, width, stream, msg)) return 1;
    for (j = 0; j < n; j++) error_stream_draw(&s, out + j * width);
    return 0;
}

API void t_coil_currents(const double *c, double F_z, double z_hat, double *out) {
    Commutation com;
    com.tau = c[0]; com.K_f0 = c[1]; com.K2 = c[2]; com.K3 = c[3]; com.x_hat = c[4];
    com.y_hat = c[5];
    coil_currents(&com, F_z, z_hat, out);
}

API void t_plan(double z_ce, double dT_frac, double tau, double m, double g, double *out) {
    Plan p = plan(z_ce, dT_frac, tau, m, g);
    out[0] = p.z_cf; out[1] = p.t_run; out[2] = p.dT; out[3] = p.P_zmax;
}

API double t_rise_power(double z, double z_ce, double tau, double m, double g) {
    return rise_power(z, z_ce, tau, m, g);
}

API int t_conditions(double t_run, double dT, double t_c, double P_zt, double P_zmin,
                     double P_zmax, char *msg) {
    return check_conditions(t_run, dT, t_c, P_zt, P_zmin, P_zmax, msg);
}

/* A plant run: opt = (inductance, amp_err, per_coil, seed, n_sub), free[6], restitution;
 * currents (n, 12); out per step: q(6) qd(6) u(12) i(12) wrench(6) contact v_impact
 * touchdowns = 45 values. */
API int t_plant_run(const double *p, const int *free_, double restitution, const double *q0,
                    const double *opt, const char *dist, const double *currents, int n, double h,
                    double *out, char *msg) {
    MotorParams m = params_of(p);
    static Plant pl;
    Body b;
    PlantOptions o;
    int j, k;
    b.m = m.m; b.g = m.g; b.inertia[0] = m.Ixx; b.inertia[1] = m.Iyy; b.inertia[2] = m.Izz;
    for (j = 0; j < 6; j++) b.free[j] = free_[j];
    b.restitution = restitution;
    plant_options_default(&o);
    o.inductance = opt[0]; o.amp_err = opt[1]; o.amp_per_coil = (int)opt[2];
    o.seed = (long long)opt[3]; o.n_sub = (int)opt[4]; o.amp_dist = dist;
    if (plant_init(&pl, &m, &b, q0, &o, msg)) return 1;
    for (k = 0; k < n; k++) {
        double *r = out + k * 45;
        plant_step(&pl, currents + k * 12, h);
        memcpy(r, pl.mover.q, 6 * sizeof(double));
        memcpy(r + 6, pl.mover.qd, 6 * sizeof(double));
        memcpy(r + 12, pl.u, 12 * sizeof(double));
        memcpy(r + 24, pl.i, 12 * sizeof(double));
        memcpy(r + 36, pl.wrench, 6 * sizeof(double));
        r[42] = pl.mover.contact; r[43] = pl.mover.v_impact; r[44] = pl.mover.touchdowns;
    }
    return 0;
}

/* opt = (R_hat, power_err, sigma_u, sigma_i, lsb_u, lsb_i, window, seed); u, i (n, 6);
 * out (n, 3) */
API int t_meter_run(const double *opt, const char *model, const double *u, const double *i,
                    int n, double *out, char *msg) {
    static PowerMeter pm;
    MeterOptions o;
    int k;
    o.R_hat = opt[0]; o.power_err = opt[1]; o.sigma_u = opt[2]; o.sigma_i = opt[3];
    o.lsb_u = opt[4]; o.lsb_i = opt[5]; o.window = (int)opt[6]; o.seed = (long long)opt[7];
    o.model = model;
    if (power_meter_init(&pm, &o, msg)) return 1;
    for (k = 0; k < n; k++) power_meter_measure(&pm, u + 6 * k, i + 6 * k, out + 3 * k);
    return 0;
}

Body body_of(const MotorParams *m, const int *free_, double restitution) {
    Body b;
    int j;
    memset(&b, 0, sizeof b);
    b.m = m->m; b.g = m->g; b.inertia[0] = m->Ixx; b.inertia[1] = m->Iyy; b.inertia[2] = m->Izz;
    for (j = 0; j < 6; j++) b.free[j] = free_[j];
    b.restitution = restitution;
    return b;
}

void mover_rows(Mover *mv, const double *currents, int n, double h, double *out) {
    int k;
    for (k = 0; k < n; k++) {
        double *r = out + k * MOVER_ROW;
        mover_step(mv, currents + k * 12, h);
        memcpy(r, mv->q, 6 * sizeof(double));
        memcpy(r + 6, mv->qd, 6 * sizeof(double));
        r[12] = mv->contact; r[13] = mv->v_impact; r[14] = mv->touchdowns;
        r[15] = mover_contact_force(mv);
    }
}
