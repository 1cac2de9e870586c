/* Flat entry points into the mass-properties and corner-contact model (models/native/src
 * dynamics.c) for tests/test_native_mass.py. */
#include <string.h>

#include "dynamics.h"
#include "message.h"
#include "plant.h"
#include "testapi.h"

#define N_PLANT 46

/* body = (m, g, I0, I1, I2); M (6 x 6) and rhs (6) of M qdd = rhs */
API void t_mass_terms(const double *body, const double *com, const double *q, const double *qd,
                      const double *wrench, double *M, double *rhs) {
    Body b;
    double Mm[6][6];
    memset(&b, 0, sizeof b);
    b.m = body[0]; b.g = body[1];
    b.inertia[0] = body[2]; b.inertia[1] = body[3]; b.inertia[2] = body[4];
    mass_terms(&b, com, q, qd, wrench, Mm, rhs);
    memcpy(M, Mm, sizeof Mm);
}

/* corner gap and row: out = gap, row (6), kappa */
API void t_corner(const double *q, const double *qd, const double *corner, double *out) {
    out[0] = corner_gap(q, corner);
    corner_row(q, qd, corner, out + 1, out + 7);
}

/* the complementarity problem: A (n x n), b (n); out = nT, T (4), lam (4), w (4) */
API void t_lcp(int n, const double *A, const double *b, double tol_lam, double tol_w,
               double *out) {
    double Am[MAX_CORNERS][MAX_CORNERS], bm[MAX_CORNERS] = {0}, lam[MAX_CORNERS], w[MAX_CORNERS];
    int T[MAX_CORNERS], nT, r, c;
    for (r = 0; r < n; r++) {
        bm[r] = b[r];
        for (c = 0; c < n; c++) Am[r][c] = A[r * n + c];
    }
    lcp(n, Am, bm, tol_lam, tol_w, T, &nT, lam, w);
    out[0] = nT;
    for (r = 0; r < nT; r++) { out[1 + r] = T[r]; out[5 + r] = lam[r]; }
    for (r = 0; r < n; r++) out[9 + r] = w[r];
}

/* A mover run: com (3), foot (2), q0, qd0 (6 each), currents (n, 12); out per step: q (6)
 * qd (6) contact v_impact touchdowns contact_force = MOVER_ROW values. */
API int t_mass_run(const double *p, const int *free_, double restitution, const double *com,
                   const double *foot, const double *q0, const double *qd0, int n_sub,
                   const double *currents, int n, double h, double *out, char *msg) {
    MotorParams m = params_of(p);
    static Mover mv;
    Body b = body_of(&m, free_, restitution);
    int j;
    if (mover_init(&mv, &m, &b, q0, n_sub, msg)) return 1;
    for (j = 0; j < 6; j++) mv.qd[j] = b.free[j] ? qd0[j] : 0.0;
    if (mover_set_mass(&mv, com, foot, msg)) return 1;
    mover_rows(&mv, currents, n, h, out);
    return 0;
}

/* A plant run with the mass options (as the plant FMU builds it); out per step: q (6) qd (6)
 * u (12) i (12) wrench (6) contact v_impact touchdowns energy = N_PLANT values. */
API int t_plant_mass_run(const double *p, const int *free_, double restitution,
                         const double *com, const double *foot, const double *q0,
                         const double *currents, int n, double h, double *out, char *msg) {
    MotorParams m = params_of(p);
    static Plant pl;
    Body b = body_of(&m, free_, restitution);
    PlantOptions o;
    int k;
    plant_options_default(&o);
    if (plant_init(&pl, &m, &b, q0, &o, msg)) return 1;
    if (mover_set_mass(&pl.mover, com, foot, msg)) return 1;
    for (k = 0; k < n; k++) {
        double *r = out + k * N_PLANT;
        plant_step(&pl, currents + k * 12, h);
        memcpy(r, pl.mover.q, 6 * sizeof(double));
        memcpy(r + 6, pl.mover.qd, 6 * sizeof(double));
        memcpy(r + 12, pl.u, 12 * sizeof(double));
        memcpy(r + 24, pl.i, 12 * sizeof(double));
        memcpy(r + 36, pl.wrench, 6 * sizeof(double));
        r[42] = pl.mover.contact; r[43] = pl.mover.v_impact; r[44] = pl.mover.touchdowns;
        r[45] = mechanical_energy(&b, com, pl.mover.q, pl.mover.qd);
    }
    return 0;
}
