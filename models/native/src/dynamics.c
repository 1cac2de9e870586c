#include "dynamics.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "message.h"
#include "params.h"

enum { FREE, STICK, SLIP };  /* friction mode of a pass: none (airborne, frictionless), ... */

static double dot(const double *a, const double *b, int n) {
    double s = 0.0;
    int j;
    for (j = 0; j < n; j++) s += a[j] * b[j];
    return s;
}

static int member(const int *set, int n, int j) {
    int k;
    for (k = 0; k < n; k++) if (set[k] == j) return 1;
    return 0;
}

static int mass_offset(const Mover *mv) {
    return mv->com[0] != 0.0 || mv->com[1] != 0.0 || mv->com[2] != 0.0 || mv->foot[0] != 0.0
           || mv->foot[1] != 0.0;
}

int mover_init(Mover *mv, const MotorParams *p, const Body *body, const double q0[6],
               int n_sub, char *msg) {
    int j;
    if (!(body->restitution >= 0.0 && body->restitution <= 1.0)) {
        char r[32];
        snprintf(msg, MESSAGE_MAX, "parameter restitution = %s must be in [0, 1]",
                 repr_double(body->restitution, r));
        return 1;
    }
    if (n_sub < 1) {
        snprintf(msg, MESSAGE_MAX, "parameter n_sub = %d must be an integer >= 1", n_sub);
        return 1;
    }
    for (j = 0; j < 6; j++)
        if (!isfinite(q0[j])) {
            snprintf(msg, MESSAGE_MAX, "initial pose [%g, %g, %g, %g, %g, %g] must be 6 finite "
                     "numbers", q0[0], q0[1], q0[2], q0[3], q0[4], q0[5]);
            return 1;
        }
    if (q0[2] < 0) {
        char r[32];
        snprintf(msg, MESSAGE_MAX, "initial z = %s m is below the stator surface (z >= 0)",
                 repr_double(q0[2], r));
        return 1;
    }
    memset(mv, 0, sizeof *mv);
    mv->body = *body;
    mv->n_sub = n_sub;
    wrench_model_init(&mv->model, p);
    mv->model.xy_held = !body->free[0] && !body->free[1];
    for (j = 0; j < 3; j++) mv->model.tilt_free[j] = body->free[3 + j];
    for (j = 0; j < 6; j++) mv->q[j] = q0[j];
    mv->z_free = body->free[2];
    mv->rotating = body->free[3] || body->free[4] || body->free[5];
    mv->contact = mv->z_free && mv->q[2] == 0.0 && mv->qd[2] <= 0.0;
    return 0;
}

static int mass_setup(Mover *mv, char *msg) {
    const Body *b = &mv->body;
    int j;
    /* the footprint's lowest point below the origin at a held attitude (0: the origin) */
    mv->z_floor = 0.0;
    if (mv->foot[0] != 0.0 || mv->foot[1] != 0.0) {
        double low;
        mv->z_floor = fabs(sin(mv->q[4])) * mv->foot[0]
                      + fabs(cos(mv->q[4]) * sin(mv->q[3])) * mv->foot[1];
        low = mv->q[2] - mv->z_floor;
        if (low < -TOUCH_GAP) {
            char r[32];
            snprintf(msg, MESSAGE_MAX, "initial pose puts the footprint's lowest corner at z = %s "
                     "m, below the stator surface (z >= 0)", repr_double(low, r));
            return 1;
        }
        if (mv->z_free && !mv->rotating && low <= TOUCH_GAP) mv->q[2] = mv->z_floor;
    }
    mv->contact = mv->z_free && mv->q[2] == mv->z_floor && mv->qd[2] <= 0.0;
    if (mv->contact) mv->qd[2] = 0.0;
    mv->nP = 0;                /* the planar DOFs friction acts on (yaw: on a footprint) */
    for (j = 0; j < 6; j++)
        if ((j == 0 || j == 1 || j == 5) && b->free[j]
            && (j != 5 || mv->foot[0] != 0.0 || mv->foot[1] != 0.0))
            mv->P[mv->nP++] = j;
    mv->friction = mv->mu_s > 0.0 && mv->nP > 0;
    mv->mass = mv->rotating && (mass_offset(mv) || mv->friction);
    if (mv->mass) {
        double fx = mv->foot[0], fy = mv->foot[1];
        if (fx == 0.0 && fy == 0.0) {
            mv->n_corners = 1;
            mv->corners[0][0] = 0.0; mv->corners[0][1] = 0.0;
        } else {
            mv->n_corners = 4;
            mv->corners[0][0] = fx;  mv->corners[0][1] = fy;
            mv->corners[1][0] = -fx; mv->corners[1][1] = fy;
            mv->corners[2][0] = -fx; mv->corners[2][1] = -fy;
            mv->corners[3][0] = fx;  mv->corners[3][1] = -fy;
        }
        mv->nf = 0;
        for (j = 0; j < 6; j++) if (b->free[j]) mv->fidx[mv->nf++] = j;
        mv->nfa = mv->nfh = 0;
        for (j = 0; j < mv->nf; j++) {
            mv->fidx_all[mv->nfa++] = mv->fidx[j];
            if (!member(mv->P, mv->nP, mv->fidx[j])) mv->fidx_held[mv->nfh++] = mv->fidx[j];
        }
        mv->touch = mv->z_free || ((fx != 0.0 || fy != 0.0) && (b->free[3] || b->free[4]));
        mv->nS = mv->nT = 0;
        if (mv->touch)
            for (j = 0; j < mv->n_corners; j++) {
                double row[6], kap;
                corner_row(mv->q, mv->qd, mv->corners[j], row, &kap);
                if (corner_gap(mv->q, mv->corners[j]) <= TOUCH_GAP && dot(row, mv->qd, 6) <= 0.0)
                    mv->S[mv->nS++] = j;
            }
        mv->contact = mv->nS > 0;
    }
    return 0;
}

int mover_set_mass(Mover *mv, const double com[3], const double foot[2], char *msg) {
    static const char *com_names[3] = {"com_x", "com_y", "com_z"};
    static const char *foot_names[2] = {"foot_x", "foot_y"};
    int j;
    for (j = 0; j < 3; j++)
        if (!isfinite(com[j])) {
            char r[32];
            snprintf(msg, MESSAGE_MAX, "parameter %s = %s must be a finite number", com_names[j],
                     repr_double(com[j], r));
            return 1;
        }
    for (j = 0; j < 2; j++)
        if (!(isfinite(foot[j]) && foot[j] >= 0.0)) {
            char r[32];
            snprintf(msg, MESSAGE_MAX, "parameter %s = %s must be a finite number >= 0",
                     foot_names[j], repr_double(foot[j], r));
            return 1;
        }
    for (j = 0; j < 3; j++) mv->com[j] = com[j];
    for (j = 0; j < 2; j++) mv->foot[j] = foot[j];
    return mass_setup(mv, msg);
}

int mover_set_friction(Mover *mv, double mu_static, double mu_kinetic, char *msg) {
    static const char *names[2] = {"mu_static", "mu_kinetic"};
    double mu[2];
    char r[32], r2[32];
    int j;
    mu[0] = mu_static; mu[1] = mu_kinetic;
    for (j = 0; j < 2; j++)
        if (!(isfinite(mu[j]) && mu[j] >= 0.0)) {
            snprintf(msg, MESSAGE_MAX, "parameter %s = %s must be a finite number >= 0", names[j],
                     repr_double(mu[j], r));
            return 1;
        }
    if (mu_kinetic > mu_static) {
        snprintf(msg, MESSAGE_MAX, "parameter mu_kinetic = %s must be <= mu_static = %s",
                 repr_double(mu_kinetic, r), repr_double(mu_static, r2));
        return 1;
    }
    mv->mu_s = mu_static;
    mv->mu_k = mu_kinetic;
    return mass_setup(mv, msg);
}

/* --- forces ---------------------------------------------------------------------------- */
static void set_currents(Mover *mv, const double currents[N_COILS]) {
    int m, k, j;
    for (j = 0; j < N_COILS; j++) mv->i[j] = currents[j];
    if (mv->rotating) return;
    if (mv->model.geo.n_waves != 2) {       /* Halbach modes: wrench.c's fast paths */
        wrench_model_currents(&mv->model, mv->q, mv->i);
        return;
    }
    wrench_model_basis(&mv->model, mv->q + 3);
    for (m = 0; m < mv->model.geo.n_waves; m++)
        for (k = 0; k < 6; k++) {
            cplx s = c_make(0, 0);
            for (j = 0; j < N_COILS; j++) s = c_add(s, c_scale(mv->i[j], mv->model.G[m][k][j]));
            mv->Gi[m][k] = s;
        }
}

static void wrench_at(Mover *mv, const double q[6], double wrench[6]) {
    int k, j;
    if (!mv->rotating && mv->model.geo.n_waves != 2) {   /* Halbach modes */
        wrench_model_held(&mv->model, q, 6, wrench);
    } else if (!mv->rotating) {
        double k_ = mv->model.geo.k, ez = exp(-k_ * q[2]);
        cplx e0 = c_make(ez * cos(k_ * q[0]), ez * sin(k_ * q[0]));
        cplx e1 = c_make(ez * cos(k_ * q[1]), ez * sin(k_ * q[1]));
        for (k = 0; k < 6; k++) wrench[k] = c_add(c_mul(e0, mv->Gi[0][k]), c_mul(e1, mv->Gi[1][k])).re;
    } else if (wrench_model_tilt_held(&mv->model)) {     /* first harmonic, tilting */
        wrench_model_tilt_wrench(&mv->model, q, mv->i, wrench);
    } else {
        double gamma[6][N_COILS];
        wrench_model_matrix(&mv->model, q, gamma);
        for (k = 0; k < 6; k++) {
            double s = 0.0;
            for (j = 0; j < N_COILS; j++) s += gamma[k][j] * mv->i[j];
            wrench[k] = s;
        }
    }
}

/* --- translation only (attitude held): state s = (x, y, z, vx, vy, vz) ------------------ */
/* Coulomb friction on the translation path: resting (z held), x and/or y free */
static void force_t(const Mover *mv, double x, double y, double z, double F[3]) {
    double k = mv->model.geo.k, ez, e0r, e0i, e1r, e1i;     /* the sums of acc_t */
    const cplx *g0, *g1;
    int j;
    if (mv->model.geo.n_waves != 2) {
        double q[3];
        q[0] = x; q[1] = y; q[2] = z;
        wrench_model_held(&mv->model, q, 3, F);
        return;
    }
    ez = exp(-k * z);
    e0r = ez * cos(k * x); e0i = ez * sin(k * x);
    e1r = ez * cos(k * y); e1i = ez * sin(k * y);
    g0 = mv->Gi[0]; g1 = mv->Gi[1];
    for (j = 0; j < 3; j++)
        F[j] = (e0r * g0[j].re - e0i * g0[j].im) + (e1r * g1[j].re - e1i * g1[j].im);
}

/* Accelerations of a resting pass: none while stuck; sliding, the kinetic force mu_k N against
 * the slip velocity, or against the pass's slip direction where an RK4 stage has overshot the
 * stop (the stop itself is located by substep). */
static void acc_tf(const Mover *mv, double x, double y, double z, double vx, double vy,
                   double a[3]) {
    double F[3], m = mv->body.m, N, fk, ux, uy, d0, d1;
    const int *f = mv->body.free;
    a[0] = a[1] = a[2] = 0.0;
    if (mv->fmode == STICK) return;
    force_t(mv, x, y, z, F);
    N = m * mv->body.g - F[2];
    fk = N > 0.0 ? mv->mu_k * N : 0.0;
    ux = f[0] ? vx : 0.0;
    uy = f[1] ? vy : 0.0;
    d0 = mv->fdir[0][0]; d1 = mv->fdir[0][1];
    if (ux * d0 + uy * d1 > 0.0) {
        double sp = sqrt(ux * ux + uy * uy);
        d0 = ux / sp; d1 = uy / sp;
    }
    a[0] = f[0] ? (F[0] - fk * d0) / m : 0.0;
    a[1] = f[1] ? (F[1] - fk * d1) / m : 0.0;
}

/* Stick or slip for a resting pass from state s: moving, slip; at rest, stick while the
 * in-plane force of the free DOFs is within mu_s N. */
static int friction_t(Mover *mv, const double *s) {
    double F[3], ux, uy, Fx, Fy, Ft;
    const int *f = mv->body.free;
    ux = f[0] ? s[3] : 0.0;
    uy = f[1] ? s[4] : 0.0;
    if (ux != 0.0 || uy != 0.0) {
        double sp = sqrt(ux * ux + uy * uy);
        mv->fref[0] = ux; mv->fref[1] = uy; mv->has_fref = 1;
        mv->fdir[0][0] = ux / sp; mv->fdir[0][1] = uy / sp;
        return SLIP;
    }
    force_t(mv, s[0], s[1], s[2], F);
    Fx = f[0] ? F[0] : 0.0;
    Fy = f[1] ? F[1] : 0.0;
    Ft = sqrt(Fx * Fx + Fy * Fy);
    if (Ft == 0.0 || Ft <= mv->mu_s * (mv->body.m * mv->body.g - F[2])) return STICK;
    mv->fdir[0][0] = Fx / Ft; mv->fdir[0][1] = Fy / Ft;
    mv->has_fref = 0;
    return SLIP;
}

static void acc_t(const Mover *mv, double x, double y, double z, int zfree, double vx, double vy,
                  double a[3]) {
    double k = mv->model.geo.k, ez, m = mv->body.m, e0r, e0i, e1r, e1i;
    const cplx *g0, *g1;
    if (mv->fmode) {
        acc_tf(mv, x, y, z, vx, vy, a);
        return;
    }
    if (mv->model.geo.n_waves != 2) {          /* Halbach modes */
        double q[3], F[3];
        q[0] = x; q[1] = y; q[2] = z;
        wrench_model_held(&mv->model, q, 3, F);
        a[0] = mv->body.free[0] ? F[0] / m : 0.0;
        a[1] = mv->body.free[1] ? F[1] / m : 0.0;
        a[2] = zfree ? F[2] / m - mv->body.g : 0.0;
        return;
    }
    ez = exp(-k * z);
    e0r = ez * cos(k * x); e0i = ez * sin(k * x);
    e1r = ez * cos(k * y); e1i = ez * sin(k * y);
    g0 = mv->Gi[0]; g1 = mv->Gi[1];
    a[0] = mv->body.free[0] ? ((e0r * g0[0].re - e0i * g0[0].im) +
                               (e1r * g1[0].re - e1i * g1[0].im)) / m : 0.0;
    a[1] = mv->body.free[1] ? ((e0r * g0[1].re - e0i * g0[1].im) +
                               (e1r * g1[1].re - e1i * g1[1].im)) / m : 0.0;
    a[2] = zfree ? ((e0r * g0[2].re - e0i * g0[2].im) +
                    (e1r * g1[2].re - e1i * g1[2].im)) / m - mv->body.g : 0.0;
}

static void rk4_t(Mover *mv, const double *s, double h, int zfree, double *out) {
    double x = s[0], y = s[1], z = s[2], vx = s[3], vy = s[4], vz = s[5];
    double h2 = h / 2, h6 = h / 6, a1[3], a2[3], a3[3], a4[3], v2[3], v3[3], v4[3];
    acc_t(mv, x, y, z, zfree, vx, vy, a1);
    v2[0] = vx + h2 * a1[0]; v2[1] = vy + h2 * a1[1]; v2[2] = vz + h2 * a1[2];
    acc_t(mv, x + h2 * vx, y + h2 * vy, z + h2 * vz, zfree, v2[0], v2[1], a2);
    v3[0] = vx + h2 * a2[0]; v3[1] = vy + h2 * a2[1]; v3[2] = vz + h2 * a2[2];
    acc_t(mv, x + h2 * v2[0], y + h2 * v2[1], z + h2 * v2[2], zfree, v3[0], v3[1], a3);
    v4[0] = vx + h * a3[0]; v4[1] = vy + h * a3[1]; v4[2] = vz + h * a3[2];
    acc_t(mv, x + h * v3[0], y + h * v3[1], z + h * v3[2], zfree, v4[0], v4[1], a4);
    out[0] = x + h6 * (vx + 2 * v2[0] + 2 * v3[0] + v4[0]);
    out[1] = y + h6 * (vy + 2 * v2[1] + 2 * v3[1] + v4[1]);
    out[2] = z + h6 * (vz + 2 * v2[2] + 2 * v3[2] + v4[2]);
    out[3] = vx + h6 * (a1[0] + 2 * a2[0] + 2 * a3[0] + a4[0]);
    out[4] = vy + h6 * (a1[1] + 2 * a2[1] + 2 * a3[1] + a4[1]);
    out[5] = vz + h6 * (a1[2] + 2 * a2[2] + 2 * a3[2] + a4[2]);
}

/* --- general: state y = (q, qd) ---------------------------------------------------------- */
static void angular_jacobian(const double angles[3], double E[3][3], double dcols[3][3]) {
    double ct = cos(angles[1]), st = sin(angles[1]), cp = cos(angles[2]), sp = sin(angles[2]);
    E[0][0] = cp * ct; E[0][1] = -sp; E[0][2] = 0.0;
    E[1][0] = sp * ct; E[1][1] = cp;  E[1][2] = 0.0;
    E[2][0] = -st;     E[2][1] = 0.0; E[2][2] = 1.0;
    /* d(column 0)/d pitch, d(column 0)/d yaw, d(column 1)/d yaw */
    dcols[0][0] = -cp * st; dcols[0][1] = -sp * st; dcols[0][2] = -ct;
    dcols[1][0] = -sp * ct; dcols[1][1] = cp * ct;  dcols[1][2] = 0.0;
    dcols[2][0] = -cp;      dcols[2][1] = -sp;      dcols[2][2] = 0.0;
}

/* Solve A x = b for n <= 3 by Gaussian elimination with partial pivoting. */
static void solve(int n, double A[3][3], double b[3], double x[3]) {
    int c, r, j;
    for (c = 0; c < n; c++) {
        int piv = c;
        for (r = c + 1; r < n; r++) if (fabs(A[r][c]) > fabs(A[piv][c])) piv = r;
        if (piv != c) {
            double t;
            for (j = 0; j < n; j++) { t = A[c][j]; A[c][j] = A[piv][j]; A[piv][j] = t; }
            t = b[c]; b[c] = b[piv]; b[piv] = t;
        }
        for (r = c + 1; r < n; r++) {
            double f = A[r][c] / A[c][c];
            for (j = c; j < n; j++) A[r][j] -= f * A[c][j];
            b[r] -= f * b[c];
        }
    }
    for (r = n - 1; r >= 0; r--) {
        double s = b[r];
        for (j = r + 1; j < n; j++) s -= A[r][j] * x[j];
        x[r] = s / A[r][r];
    }
}

static void accelerations(const Mover *mv, const double q[6], const double qd[6],
                          const double wrench[6], const int mask[6], double qdd[6]) {
    const Body *b = &mv->body;
    int j, r, c;
    for (j = 0; j < 6; j++) qdd[j] = 0.0;
    if (mask[0] || mask[1] || mask[2]) {
        double acc[3];
        for (j = 0; j < 3; j++) acc[j] = wrench[j] / b->m;
        acc[2] -= b->g;
        for (j = 0; j < 3; j++) qdd[j] = mask[j] ? acc[j] : 0.0;
    }
    if (mask[3] || mask[4] || mask[5]) {
        double R[3][3], Iw[3][3], E[3][3], dc[3][3], om[3], Iom[3], Ed_ed[3], IEd[3], t[3];
        double rhs[3], M[3][3], EI[3][3], A[3][3], bb[3], x[3];
        const double *ed = qd + 3;
        int idx[3], n = 0;
        rotation(q[3], q[4], q[5], R);
        for (r = 0; r < 3; r++)                    /* I_w = R diag(I) R^T */
            for (c = 0; c < 3; c++)
                Iw[r][c] = R[r][0] * b->inertia[0] * R[c][0] + R[r][1] * b->inertia[1] * R[c][1]
                           + R[r][2] * b->inertia[2] * R[c][2];
        angular_jacobian(q + 3, E, dc);
        for (r = 0; r < 3; r++) om[r] = E[r][0] * ed[0] + E[r][1] * ed[1] + E[r][2] * ed[2];
        for (r = 0; r < 3; r++)
            Ed_ed[r] = ed[0] * (ed[1] * dc[0][r] + ed[2] * dc[1][r]) + ed[1] * ed[2] * dc[2][r];
        for (r = 0; r < 3; r++) {
            Iom[r] = Iw[r][0] * om[0] + Iw[r][1] * om[1] + Iw[r][2] * om[2];
            IEd[r] = Iw[r][0] * Ed_ed[0] + Iw[r][1] * Ed_ed[1] + Iw[r][2] * Ed_ed[2];
        }
        t[0] = wrench[3] - (om[1] * Iom[2] - om[2] * Iom[1]) - IEd[0];
        t[1] = wrench[4] - (om[2] * Iom[0] - om[0] * Iom[2]) - IEd[1];
        t[2] = wrench[5] - (om[0] * Iom[1] - om[1] * Iom[0]) - IEd[2];
        for (r = 0; r < 3; r++) rhs[r] = E[0][r] * t[0] + E[1][r] * t[1] + E[2][r] * t[2];
        for (r = 0; r < 3; r++)                    /* M = E^T I_w E */
            for (c = 0; c < 3; c++)
                EI[r][c] = E[0][r] * Iw[0][c] + E[1][r] * Iw[1][c] + E[2][r] * Iw[2][c];
        for (r = 0; r < 3; r++)
            for (c = 0; c < 3; c++)
                M[r][c] = EI[r][0] * E[0][c] + EI[r][1] * E[1][c] + EI[r][2] * E[2][c];
        for (j = 0; j < 3; j++) if (mask[3 + j]) idx[n++] = j;
        for (r = 0; r < n; r++) {
            for (c = 0; c < n; c++) A[r][c] = M[idx[r]][idx[c]];
            bb[r] = rhs[idx[r]];
        }
        solve(n, A, bb, x);
        for (r = 0; r < n; r++) qdd[3 + idx[r]] = x[r];
    }
}

static void deriv_g(Mover *mv, const double *y, const int mask[6], double *dy) {
    double wrench[6];
    int j;
    wrench_at(mv, y, wrench);
    for (j = 0; j < 6; j++) dy[j] = y[6 + j];
    accelerations(mv, y, y + 6, wrench, mask, dy + 6);
}

static void rk4_g(Mover *mv, const double *y, double h, int zfree, double *out) {
    double k1[12], k2[12], k3[12], k4[12], t[12];
    int mask[6], j;
    for (j = 0; j < 6; j++) mask[j] = mv->body.free[j];
    mask[2] = zfree;
    deriv_g(mv, y, mask, k1);
    for (j = 0; j < 12; j++) t[j] = y[j] + (h / 2) * k1[j];
    deriv_g(mv, t, mask, k2);
    for (j = 0; j < 12; j++) t[j] = y[j] + (h / 2) * k2[j];
    deriv_g(mv, t, mask, k3);
    for (j = 0; j < 12; j++) t[j] = y[j] + h * k3[j];
    deriv_g(mv, t, mask, k4);
    for (j = 0; j < 12; j++) out[j] = y[j] + (h / 6) * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
}

/* --- mass properties and corner contact (options) ------------------------------------------- */
static void cross3(const double a[3], const double b[3], double out[3]) {
    double o0 = a[1] * b[2] - a[2] * b[1], o1 = a[2] * b[0] - a[0] * b[2],
           o2 = a[0] * b[1] - a[1] * b[0];
    out[0] = o0; out[1] = o1; out[2] = o2;
}

static void mat_vec3(double A[3][3], const double v[3], double out[3]) {
    int r;
    for (r = 0; r < 3; r++) out[r] = A[r][0] * v[0] + A[r][1] * v[1] + A[r][2] * v[2];
}

/* 0 and x with A x = b (n <= 6), or 1 if A is singular */
static int solve_checked(int n, double A[6][6], const double b_in[6], double x[6]) {
    double b[6], scale = 0.0;
    int c, r, j;
    for (r = 0; r < n; r++) {
        b[r] = b_in[r];
        for (c = 0; c < n; c++) if (fabs(A[r][c]) > scale) scale = fabs(A[r][c]);
    }
    for (c = 0; c < n; c++) {
        int piv = c;
        for (r = c + 1; r < n; r++) if (fabs(A[r][c]) > fabs(A[piv][c])) piv = r;
        if (!(fabs(A[piv][c]) > SINGULAR * scale)) return 1;
        if (piv != c) {
            double t;
            for (j = 0; j < n; j++) { t = A[c][j]; A[c][j] = A[piv][j]; A[piv][j] = t; }
            t = b[c]; b[c] = b[piv]; b[piv] = t;
        }
        for (r = c + 1; r < n; r++) {
            double f = A[r][c] / A[c][c];
            for (j = c; j < n; j++) A[r][j] -= f * A[c][j];
            b[r] -= f * b[c];
        }
    }
    for (r = n - 1; r >= 0; r--) {
        double s = b[r];
        for (j = r + 1; j < n; j++) s -= A[r][j] * x[j];
        x[r] = s / A[r][r];
    }
    return 0;
}

void mass_terms(const Body *b, const double com[3], const double q[6], const double qd[6], const double wrench[6],
                double M[6][6], double rhs[6]) {
    double m = b->m, g = b->g, R[3][3], c[3], Io[3][3], cc, E[3][3], dc[3][3], w[3], Ed[3];
    double wc[3], wwc[3], cEd[3], mg, Iow[3], IoEd[3], wIw[3], f_t[3], t_r[3], EI[3][3];
    const double *In = b->inertia, *ed = qd + 3;
    int r, s, j;
    rotation(q[3], q[4], q[5], R);
    mat_vec3(R, com, c);
    for (r = 0; r < 3; r++)
        for (s = 0; s < 3; s++)
            Io[r][s] = R[r][0] * In[0] * R[s][0] + R[r][1] * In[1] * R[s][1]
                       + R[r][2] * In[2] * R[s][2];
    cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    for (r = 0; r < 3; r++)              /* parallel axes: I_O = I_c + m (|c|^2 1 - c c^T) */
        for (s = 0; s < 3; s++) Io[r][s] += m * ((r == s ? cc : 0.0) - c[r] * c[s]);
    angular_jacobian(q + 3, E, dc);
    mat_vec3(E, ed, w);
    for (r = 0; r < 3; r++)
        Ed[r] = ed[0] * (ed[1] * dc[0][r] + ed[2] * dc[1][r]) + ed[1] * ed[2] * dc[2][r];
    cross3(w, c, wc);
    cross3(w, wc, wwc);
    cross3(c, Ed, cEd);
    mg = m * g;
    mat_vec3(Io, w, Iow);
    mat_vec3(Io, Ed, IoEd);
    cross3(w, Iow, wIw);
    f_t[0] = wrench[0] - m * wwc[0] + m * cEd[0];
    f_t[1] = wrench[1] - m * wwc[1] + m * cEd[1];
    f_t[2] = wrench[2] - mg - m * wwc[2] + m * cEd[2];
    t_r[0] = wrench[3] - mg * c[1] - wIw[0] - IoEd[0];
    t_r[1] = wrench[4] + mg * c[0] - wIw[1] - IoEd[1];
    t_r[2] = wrench[5] - wIw[2] - IoEd[2];
    for (r = 0; r < 3; r++) {
        rhs[r] = f_t[r];
        rhs[3 + r] = E[0][r] * t_r[0] + E[1][r] * t_r[1] + E[2][r] * t_r[2];
    }
    for (r = 0; r < 6; r++) for (s = 0; s < 6; s++) M[r][s] = 0.0;
    for (r = 0; r < 3; r++) M[r][r] = m;
    for (j = 0; j < 3; j++) {            /* -m [c]x E and its transpose */
        double col[3], cE[3];
        col[0] = E[0][j]; col[1] = E[1][j]; col[2] = E[2][j];
        cross3(c, col, cE);
        for (r = 0; r < 3; r++) {
            M[r][3 + j] = -m * cE[r];
            M[3 + j][r] = -m * cE[r];
        }
    }
    for (r = 0; r < 3; r++)
        for (s = 0; s < 3; s++)
            EI[r][s] = E[0][r] * Io[0][s] + E[1][r] * Io[1][s] + E[2][r] * Io[2][s];
    for (r = 0; r < 3; r++)
        for (s = 0; s < 3; s++)
            M[3 + r][3 + s] = EI[r][0] * E[0][s] + EI[r][1] * E[1][s] + EI[r][2] * E[2][s];
}

double corner_gap(const double q[6], const double corner[2]) {
    double sr = sin(q[3]), sp = sin(q[4]), cp = cos(q[4]);
    return q[2] + (cp * sr * corner[1] - sp * corner[0]);
}

void corner_row(const double q[6], const double qd[6], const double corner[2], double row[6],
                double *kappa) {
    double sx = corner[0], sy = corner[1];
    double sr = sin(q[3]), cr = cos(q[3]), sp = sin(q[4]), cp = cos(q[4]);
    double rd = qd[3], pd = qd[4];
    double h_rr = -cp * sr * sy, h_rp = -sp * cr * sy, h_pp = sp * sx - cp * sr * sy;
    *kappa = rd * (rd * h_rr + 2.0 * pd * h_rp) + pd * pd * h_pp;
    row[0] = 0.0; row[1] = 0.0; row[2] = 1.0;
    row[3] = cp * cr * sy; row[4] = -cp * sx - sp * sr * sy; row[5] = 0.0;
}

void lcp(int n, double A[MAX_CORNERS][MAX_CORNERS], const double b[MAX_CORNERS], double tol_lam,
         double tol_w, int T[MAX_CORNERS], int *nT, double lam[MAX_CORNERS],
         double w[MAX_CORNERS]) {
    int size, mask, r, c;
    for (size = n; size >= 0; size--)
        for (mask = 0; mask < (1 << n); mask++) {
            double As[6][6], bs[6], x[6];
            int t[MAX_CORNERS], nt = 0, ok = 1;
            for (r = 0; r < n; r++) if (mask >> r & 1) t[nt++] = r;
            if (nt != size) continue;
            for (r = 0; r < nt; r++) {
                for (c = 0; c < nt; c++) As[r][c] = A[t[r]][t[c]];
                bs[r] = -b[t[r]];
            }
            if (solve_checked(nt, As, bs, x)) continue;
            for (r = 0; r < nt; r++) if (x[r] < -tol_lam) ok = 0;
            if (!ok) continue;
            for (r = 0; r < n; r++) {
                double s = 0.0;
                for (c = 0; c < nt; c++) s += A[r][t[c]] * x[c];
                w[r] = b[r] + s;
            }
            for (r = 0; r < n; r++) if (!(mask >> r & 1) && !(w[r] >= -tol_w)) ok = 0;
            if (!ok) continue;
            for (r = 0; r < nt; r++) { T[r] = t[r]; lam[r] = x[r]; }
            *nT = nt;
            return;
        }
    *nT = 0;
    for (r = 0; r < n; r++) w[r] = b[r];
}

double mechanical_energy(const Body *b, const double com[3], const double q[6],
                         const double qd[6]) {
    double M[6][6], rhs[6], zero[6] = {0, 0, 0, 0, 0, 0}, R[3][3], T = 0.0;
    int r;
    mass_terms(b, com, q, qd, zero, M, rhs);
    for (r = 0; r < 6; r++) T += 0.5 * qd[r] * dot(M[r], qd, 6);
    rotation(q[3], q[4], q[5], R);
    return T + b->m * b->g * (q[2] + (R[2][0] * com[0] + R[2][1] * com[1] + R[2][2] * com[2]));
}

/* --- contact ------------------------------------------------------------------------------ */
typedef void (*Rk4)(Mover *mv, const double *y, double h, int zfree, double *out);

typedef double (*Gap)(Mover *mv, Rk4 rk4, const double *y, double s);

static double z_after(Mover *mv, Rk4 rk4, const double *y, double s) {
    double out[12];
    rk4(mv, y, s, 1, out);
    return out[2] - mv->z_floor;
}

/* The root of z(rk4(y, s)) on [a, b] by Brent's method (inverse quadratic or secant steps
 * inside a shrinking bracket, bisection when they do not progress), to the tolerance
 * xtol + rtol |s| of scipy's brentq as called by src/maglev. */
static double touchdown_time(Mover *mv, Rk4 rk4, const double *y, double a, double b,
                             Gap z_after) {
    const double xtol = 1e-15, rtol = 1e-12;
    double fa = z_after(mv, rk4, y, a), fb = z_after(mv, rk4, y, b), c = a, fc = fa;
    double d = b - a, e = d;
    int it;
    if (fa == 0) return a;
    if (fb == 0) return b;
    for (it = 0; it < 200; it++) {
        double tol, half, p, q, r, s;
        if ((fb > 0) == (fc > 0)) { c = a; fc = fa; d = e = b - a; }
        if (fabs(fc) < fabs(fb)) { a = b; b = c; c = a; fa = fb; fb = fc; fc = fa; }
        tol = 0.5 * (xtol + rtol * fabs(b));
        half = 0.5 * (c - b);
        if (fabs(half) <= tol || fb == 0) return b;
        if (fabs(e) >= tol && fabs(fa) > fabs(fb)) {
            s = fb / fa;
            if (a == c) {                       /* secant */
                p = 2 * half * s;
                q = 1 - s;
            } else {                            /* inverse quadratic interpolation */
                q = fa / fc;
                r = fb / fc;
                p = s * (2 * half * q * (q - r) - (b - a) * (r - 1));
                q = (q - 1) * (r - 1) * (s - 1);
            }
            if (p > 0) q = -q; else p = -p;
            if (2 * p < fmin(3 * half * q - fabs(tol * q), fabs(e * q))) { e = d; d = p / q; }
            else { d = half; e = d; }
        } else {
            d = half;
            e = d;
        }
        a = b;
        fa = fb;
        b += fabs(d) > tol ? d : (half > 0 ? tol : -tol);
        fb = z_after(mv, rk4, y, b);
    }
    return b;
}

static double slip_dot(const Mover *mv, const double *y);

/* The planar velocity after rk4(y, s) projected on the pass's start velocity. */
static double slip_after(Mover *mv, Rk4 rk4, const double *y, double s) {
    double out[12];
    rk4(mv, y, s, 0, out);
    if (mv->mass) return slip_dot(mv, out);
    return out[3] * mv->fref[0] + out[4] * mv->fref[1];
}

static int lift_off(Mover *mv) {
    double w[6];
    wrench_at(mv, mv->q, w);
    return w[2] > mv->body.m * mv->body.g;
}

/* One RK4 substep with contact; iv is the index of v_z in the state y (length n). */
static void substep(Mover *mv, double *y, int n, double hs, Rk4 rk4, int iv) {
    double remaining = hs, y_new[12];
    int j, events = 0;
    while (remaining > 0.0) {
        int zfree, grazing;
        double s, vz, bounce;
        if (mv->contact && lift_off(mv)) mv->contact = 0;
        zfree = mv->z_free && !mv->contact;
        mv->fmode = mv->friction && mv->contact ? friction_t(mv, y) : FREE;
        rk4(mv, y, remaining, zfree, y_new);
        if (mv->fmode == SLIP && mv->has_fref && events < MAX_EVENTS
            && y_new[3] * mv->fref[0] + y_new[4] * mv->fref[1] <= 0.0) {
            /* comes to rest inside this step: root of the slip velocity, then stick/slip */
            s = touchdown_time(mv, rk4, y, 0.0, remaining, slip_after);
            rk4(mv, y, s, 0, y_new);
            for (j = 0; j < n; j++) y[j] = y_new[j];
            y[3] = 0.0; y[4] = 0.0;
            remaining -= s;
            events++;
            if (remaining <= 1e-15 * hs) break;
            continue;
        }
        if (!zfree || y_new[2] >= mv->z_floor) {
            for (j = 0; j < n; j++) y[j] = y_new[j];
            mv->fmode = FREE;
            return;
        }
        s = touchdown_time(mv, rk4, y, 0.0, remaining, z_after);
        rk4(mv, y, s, 1, y_new);
        for (j = 0; j < n; j++) y[j] = y_new[j];
        remaining -= s;
        grazing = s <= 1e-12 * hs;              /* already on the surface: no second bounce */
        vz = y[iv];
        mv->v_impact = fabs(vz);
        mv->touchdowns++;
        y[2] = mv->z_floor;
        bounce = -mv->body.restitution * vz;
        if (bounce > REST_SPEED && !grazing) {
            y[iv] = bounce;
        } else {
            y[iv] = 0.0;
            mv->contact = 1;
        }
        if (remaining <= 1e-15 * hs) break;
    }
    mv->fmode = FREE;
}

/* --- general with mass properties: state y = (q, qd), active corners mv->T ------------------ */
typedef struct {                 /* the free-DOF system at a state, for the corners C */
    double a0[6], rows[MAX_CORNERS][6], X[MAX_CORNERS][6], A[MAX_CORNERS][MAX_CORNERS];
    double kap[MAX_CORNERS];
} System;

static void mass_system(Mover *mv, const double *q, const double *qd, const int *C, int nC,
                        System *sy) {
    double M[6][6], rhs[6], wrench[6], Mff[6][6], bf[6], W[6][6];
    int nf = mv->nf, a, b, r, c;
    const int *f = mv->fidx;
    wrench_at(mv, q, wrench);
    mass_terms(&mv->body, mv->com, q, qd, wrench, M, rhs);
    for (a = 0; a < nf; a++) {
        for (b = 0; b < nf; b++) Mff[a][b] = M[f[a]][f[b]];
        bf[a] = rhs[f[a]];
    }
    memcpy(W, Mff, sizeof W);
    solve_checked(nf, W, bf, sy->a0);
    for (r = 0; r < nC; r++) {
        double row[6];
        corner_row(q, qd, mv->corners[C[r]], row, &sy->kap[r]);
        for (a = 0; a < nf; a++) sy->rows[r][a] = row[f[a]];
        memcpy(W, Mff, sizeof W);
        solve_checked(nf, W, sy->rows[r], sy->X[r]);
    }
    for (r = 0; r < nC; r++)
        for (c = 0; c < nC; c++) sy->A[r][c] = dot(sy->rows[r], sy->X[c], nf);
}

/* Coulomb friction on the mass path: the planar DOFs P, at the resting corners S, each loaded
 * with an equal share of the total normal force. */
static void planar_cols(const Mover *mv, double R[3][3], int c, double G[3][2]) {
    double sx = mv->corners[c][0], sy = mv->corners[c][1];
    double px = R[0][0] * sx + R[0][1] * sy, py = R[1][0] * sx + R[1][1] * sy;
    int k;
    for (k = 0; k < mv->nP; k++) {
        int j = mv->P[k];
        G[k][0] = j == 0 ? 1.0 : j == 1 ? 0.0 : -py;
        G[k][1] = j == 0 ? 0.0 : j == 1 ? 1.0 : px;
    }
}

/* generalised kinetic friction forces on the planar DOFs (total normal force N) */
static void friction_q(const Mover *mv, const double *q, const double *qd, double N,
                       double Q[3]) {
    double R[3][3], G[3][2], fk;
    int nP = mv->nP, ci, k;
    rotation(q[3], q[4], q[5], R);
    fk = mv->mu_k * (N / mv->nS);
    for (k = 0; k < nP; k++) Q[k] = 0.0;
    for (ci = 0; ci < mv->nS; ci++) {
        int c = mv->S[ci];
        double ux = 0.0, uy = 0.0, d0 = mv->fdir[c][0], d1 = mv->fdir[c][1];
        planar_cols(mv, R, c, G);
        for (k = 0; k < nP; k++) {
            ux += G[k][0] * qd[mv->P[k]];
            uy += G[k][1] * qd[mv->P[k]];
        }
        if (ux * d0 + uy * d1 > 0.0 || (d0 == 0.0 && d1 == 0.0 && (ux != 0.0 || uy != 0.0))) {
            double sp = sqrt(ux * ux + uy * uy);
            d0 = ux / sp; d1 = uy / sp;
        }
        for (k = 0; k < nP; k++) Q[k] -= fk * (G[k][0] * d0 + G[k][1] * d1);
    }
}

/* M_ff^-1 of the generalised forces Q on the planar DOFs */
static void free_solve(const Mover *mv, const double *q, const double *qd, const double Q[3],
                       double af[6]) {
    double M[6][6], rhs[6], zero[6] = {0, 0, 0, 0, 0, 0}, Mff[6][6], bf[6];
    int nf = mv->nf, a, b, k;
    mass_terms(&mv->body, mv->com, q, qd, zero, M, rhs);
    for (a = 0; a < nf; a++) {
        for (b = 0; b < nf; b++) Mff[a][b] = M[mv->fidx[a]][mv->fidx[b]];
        bf[a] = 0.0;
        for (k = 0; k < mv->nP; k++) if (mv->P[k] == mv->fidx[a]) bf[a] = Q[k];
    }
    if (solve_checked(nf, Mff, bf, af)) for (a = 0; a < nf; a++) af[a] = 0.0;
}

/* the planar velocities of y against the pass's start ones (weights m, m, I_zz) */
static double slip_dot(const Mover *mv, const double *y) {
    double s = 0.0;
    int k;
    for (k = 0; k < mv->nP; k++)
        s += (mv->P[k] == 5 ? mv->body.inertia[2] : mv->body.m) * y[6 + mv->P[k]] * mv->fref[k];
    return s;
}

static void acc_m(Mover *mv, const double *q, const double *qd, double qdd[6]) {
    System sy;
    int nT = mv->nT, nf = mv->nf, r, i;
    mass_system(mv, q, qd, mv->T, nT, &sy);
    if (nT) {
        double A[6][6], b[6] = {0}, lam[6] = {0};
        for (r = 0; r < nT; r++) {
            for (i = 0; i < nT; i++) A[r][i] = sy.A[r][i];
            b[r] = -(dot(sy.rows[r], sy.a0, nf) + sy.kap[r]);
        }
        if (solve_checked(nT, A, b, lam)) for (r = 0; r < nT; r++) lam[r] = 0.0;
        if (mv->fmode == SLIP) {   /* kinetic friction on the load without it, then the */
            double N = 0.0, Q[3], af[6];   /* normal forces again with it */
            for (r = 0; r < nT; r++) N += lam[r];
            friction_q(mv, q, qd, N > 0.0 ? N : 0.0, Q);
            free_solve(mv, q, qd, Q, af);
            for (i = 0; i < nf; i++) sy.a0[i] += af[i];
            for (r = 0; r < nT; r++) {
                for (i = 0; i < nT; i++) A[r][i] = sy.A[r][i];
                b[r] = -(dot(sy.rows[r], sy.a0, nf) + sy.kap[r]);
            }
            if (solve_checked(nT, A, b, lam)) for (r = 0; r < nT; r++) lam[r] = 0.0;
        }
        for (i = 0; i < nf; i++) {
            double s = sy.a0[i];
            for (r = 0; r < nT; r++) s += sy.X[r][i] * lam[r];
            sy.a0[i] = s;
        }
    }
    for (i = 0; i < 6; i++) qdd[i] = 0.0;
    for (i = 0; i < nf; i++) qdd[mv->fidx[i]] = sy.a0[i];
}

static void deriv_m(Mover *mv, const double *y, double *dy) {
    int j;
    for (j = 0; j < 6; j++) dy[j] = y[6 + j];
    acc_m(mv, y, y + 6, dy + 6);
}

static void rk4_m(Mover *mv, const double *y, double h, int zfree, double *out) {
    double k1[12], k2[12], k3[12], k4[12], t[12];
    int j;
    (void)zfree;
    deriv_m(mv, y, k1);
    for (j = 0; j < 12; j++) t[j] = y[j] + (h / 2) * k1[j];
    deriv_m(mv, t, k2);
    for (j = 0; j < 12; j++) t[j] = y[j] + (h / 2) * k2[j];
    deriv_m(mv, t, k3);
    for (j = 0; j < 12; j++) t[j] = y[j] + h * k3[j];
    deriv_m(mv, t, k4);
    for (j = 0; j < 12; j++) out[j] = y[j] + (h / 6) * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
}

static double min_gap(const Mover *mv, const double *y, const int *C, int nC) {
    double g = HUGE_VAL;
    int j;
    for (j = 0; j < nC; j++) {
        double gj = corner_gap(y, mv->corners[C[j]]);
        if (gj < g) g = gj;
    }
    return g;
}

static double gap_after(Mover *mv, Rk4 rk4, const double *y, double s) {
    double out[12];
    rk4(mv, y, s, 1, out);
    return min_gap(mv, out, mv->C, mv->nC);
}

/* Resting corners at a substep's start: contact forces by the complementarity problem;
 * corners that would accelerate away leave. */
static void settle(Mover *mv, const double *y) {
    System sy;
    double b[MAX_CORNERS] = {0}, lam[MAX_CORNERS], w[MAX_CORNERS], g = mv->body.g;
    int S[MAX_CORNERS], nS = mv->nS, T[MAX_CORNERS], nT, r, n = 0;
    memcpy(S, mv->S, sizeof S);
    mass_system(mv, y, y + 6, S, nS, &sy);
    for (r = 0; r < nS; r++) b[r] = dot(sy.rows[r], sy.a0, mv->nf) + sy.kap[r];
    lcp(nS, sy.A, b, LCP_TOL * mv->body.m * g, LCP_TOL * g, T, &nT, lam, w);
    for (r = 0; r < nT; r++) { mv->T[r] = S[T[r]]; mv->lam[r] = lam[r]; }
    mv->nT = nT;
    for (r = 0; r < nS; r++)
        if (member(T, nT, r) || w[r] <= LCP_TOL * g) mv->S[n++] = S[r];
    mv->nS = n;
    mv->contact = n > 0;
}

/* Touchdown of corners Cn (others resting): Newton impact with restitution, impulses by the
 * complementarity problem (resting corners: restitution 0). */
static void impact(Mover *mv, double *y, const int *Cn, int nCn, int grazing) {
    System sy;
    double gaps[MAX_CORNERS], qf[6], v[MAX_CORNERS], ej[MAX_CORNERS], b[MAX_CORNERS];
    double Lam[MAX_CORNERS], w[MAX_CORNERS], e = mv->body.restitution, vmax = 0.0, vtol;
    double d[MAX_CORNERS], Ad[MAX_CORNERS][MAX_CORNERS];
    int N[MAX_CORNERS], nN = 0, C[MAX_CORNERS], nC = 0, T[MAX_CORNERS], nT, lo = 0, first;
    int i, j, r, c, n = 0, nf = mv->nf;
    for (i = 0; i < nCn; i++) gaps[i] = corner_gap(y, mv->corners[Cn[i]]);
    for (i = 1; i < nCn; i++) if (gaps[i] < gaps[lo]) lo = i;
    first = Cn[lo];
    for (i = 0; i < nCn; i++) if (gaps[i] - gaps[lo] <= TOUCH_GAP) N[nN++] = Cn[i];
    for (j = 0; j < mv->n_corners; j++)       /* C = sorted(S | N) */
        if (member(mv->S, mv->nS, j) || member(N, nN, j)) C[nC++] = j;
    mass_system(mv, y, y + 6, C, nC, &sy);
    for (i = 0; i < nf; i++) qf[i] = y[6 + mv->fidx[i]];
    for (r = 0; r < nC; r++) v[r] = dot(sy.rows[r], qf, nf);
    for (r = 0; r < nC; r++) if (C[r] == first) mv->v_impact = fabs(v[r]);
    mv->touchdowns++;
    for (r = 0; r < nC; r++)
        ej[r] = member(N, nN, C[r]) && !grazing && -e * v[r] > REST_SPEED ? e : 0.0;
    for (r = 0; r < nC; r++) vmax = fmax(vmax, fabs(v[r]));
    /* grazing (already on the surface at the step's start, below it at the end): a corner
     * still moving up returns within the substep and is put to rest, as the origin model
     * does: its sign flipped, the problem asks v+ <= 0 with a pull */
    for (r = 0; r < nC; r++) d[r] = grazing && member(N, nN, C[r]) && v[r] > 0.0 ? -1.0 : 1.0;
    for (r = 0; r < nC; r++)
        for (c = 0; c < nC; c++) Ad[r][c] = d[r] * sy.A[r][c] * d[c];
    for (r = 0; r < nC; r++) b[r] = d[r] * ((1.0 + ej[r]) * v[r]);
    lcp(nC, Ad, b, LCP_TOL * mv->body.m * vmax, LCP_TOL * vmax, T, &nT, Lam, w);
    for (r = 0; r < nT; r++) Lam[r] = d[T[r]] * Lam[r];
    for (i = 0; i < nf; i++) {
        double s = qf[i];
        for (r = 0; r < nT; r++) s += sy.X[T[r]][i] * Lam[r];
        qf[i] = s;
    }
    for (i = 0; i < nf; i++) y[6 + mv->fidx[i]] = qf[i];
    vtol = LCP_TOL * vmax + 1e-14;
    for (r = 0; r < nC; r++)
        if (ej[r] == 0.0 && dot(sy.rows[r], qf, nf) <= vtol) mv->S[n++] = C[r];
    mv->nS = n;
    mv->nT = 0;
    mv->contact = n > 0;
}

static void set_fidx(Mover *mv, const int *fidx, int nf) {
    memcpy(mv->fidx, fidx, 6 * sizeof(int));
    mv->nf = nf;
}

/* Settle the resting corners with friction. Moving: slip. At rest: stick (the planar DOFs
 * held for the pass) while the friction that holds them, spread over the resting corners in
 * proportion to their loads with the least sum |f_c|^2 / N_c, is within mu_s N_c at every
 * corner; else slip from rest against that friction's direction. */
static int friction_m(Mover *mv, const double *y) {
    const double *q = y, *qd = y + 6;
    double u[3], R[3][3], G[3][2];
    int nP = mv->nP, moving = 0, k, c, ci;
    for (c = 0; c < MAX_CORNERS; c++) mv->fdir[c][0] = mv->fdir[c][1] = 0.0;
    for (k = 0; k < nP; k++) {
        u[k] = qd[mv->P[k]];
        if (u[k] != 0.0) moving = 1;
    }
    if (moving) {
        settle(mv, y);
        for (k = 0; k < nP; k++) mv->fref[k] = u[k];
        mv->has_fref = 1;
        rotation(q[3], q[4], q[5], R);
        for (ci = 0; ci < mv->nS; ci++) {     /* each corner's slip direction at the start */
            double ux = 0.0, uy = 0.0;
            c = mv->S[ci];
            planar_cols(mv, R, c, G);
            for (k = 0; k < nP; k++) {
                ux += G[k][0] * u[k];
                uy += G[k][1] * u[k];
            }
            if (ux != 0.0 || uy != 0.0) {
                double sp = sqrt(ux * ux + uy * uy);
                mv->fdir[c][0] = ux / sp; mv->fdir[c][1] = uy / sp;
            }
        }
        return mv->nT ? SLIP : FREE;
    } else {
        int S0[MAX_CORNERS], nS0 = mv->nS;
        memcpy(S0, mv->S, sizeof S0);
        set_fidx(mv, mv->fidx_held, mv->nfh);
        settle(mv, y);
        if (mv->nT) {
            double qdd[6], w[6], M[6][6], rhs[6], Q[6], N = 0.0, n, K[6][6], beta[6];
            double cols[MAX_CORNERS][3][2];
            int a, b, r, stick;
            mv->fmode = FREE;
            acc_m(mv, q, qd, qdd);
            wrench_at(mv, q, w);
            mass_terms(&mv->body, mv->com, q, qd, w, M, rhs);
            for (k = 0; k < nP; k++) Q[k] = dot(M[mv->P[k]], qdd, 6) - rhs[mv->P[k]];
            for (r = 0; r < mv->nT; r++) N += mv->lam[r];
            n = N / mv->nS;
            rotation(q[3], q[4], q[5], R);
            for (ci = 0; ci < mv->nS; ci++) planar_cols(mv, R, mv->S[ci], cols[ci]);
            for (a = 0; a < nP; a++) for (b = 0; b < nP; b++) K[a][b] = 0.0;
            for (ci = 0; ci < mv->nS; ci++)
                for (a = 0; a < nP; a++)
                    for (b = 0; b < nP; b++)
                        K[a][b] += n * (cols[ci][a][0] * cols[ci][b][0]
                                        + cols[ci][a][1] * cols[ci][b][1]);
            stick = !solve_checked(nP, K, Q, beta);
            if (stick)
                for (ci = 0; ci < mv->nS; ci++) {
                    double fx = 0.0, fy = 0.0, fn;
                    for (k = 0; k < nP; k++) {
                        fx += cols[ci][k][0] * beta[k];
                        fy += cols[ci][k][1] * beta[k];
                    }
                    fx = n * fx; fy = n * fy;
                    fn = sqrt(fx * fx + fy * fy);
                    if (fn > mv->mu_s * n) stick = 0;
                    if (fn > 0.0) {
                        mv->fdir[mv->S[ci]][0] = -fx / fn; mv->fdir[mv->S[ci]][1] = -fy / fn;
                    }
                }
            if (stick) return STICK;
        }
        memcpy(mv->S, S0, sizeof S0);
        mv->nS = nS0;
        set_fidx(mv, mv->fidx_all, mv->nfa);
        settle(mv, y);
        mv->has_fref = 0;
        return mv->nT ? SLIP : FREE;
    }
}

static void substep_m(Mover *mv, double *y, double hs) {
    double remaining = hs, y_new[12];
    int j, events = 0;
    while (remaining > 0.0) {
        double s;
        int C[MAX_CORNERS], nC = 0, k = 0;
        mv->fmode = FREE;
        if (mv->friction) set_fidx(mv, mv->fidx_all, mv->nfa);
        if (mv->nS && mv->friction) mv->fmode = friction_m(mv, y);
        else if (mv->nS) settle(mv, y);
        else mv->nT = 0;
        rk4_m(mv, y, remaining, 1, y_new);
        if (mv->touch)
            for (j = 0; j < mv->n_corners; j++) if (!member(mv->S, mv->nS, j)) C[nC++] = j;
        if (!nC || min_gap(mv, y_new, C, nC) >= 0.0 || events == MAX_EVENTS) {
            if (mv->fmode == SLIP && mv->has_fref && events < MAX_EVENTS
                && slip_dot(mv, y_new) <= 0.0) {
                /* comes to rest inside this step: root of the slip velocity */
                s = touchdown_time(mv, rk4_m, y, 0.0, remaining, slip_after);
                rk4_m(mv, y, s, 1, y_new);
                for (j = 0; j < 12; j++) y[j] = y_new[j];
                for (j = 0; j < mv->nP; j++) y[6 + mv->P[j]] = 0.0;
                remaining -= s;
                events++;
                if (remaining <= 1e-15 * hs) break;
                continue;
            }
            for (j = 0; j < 12; j++) y[j] = y_new[j];
            mv->fmode = FREE;
            return;
        }
        /* touchdown of a corner inside this step: root of the lowest gap among the corners
         * that end the step below the surface, along the RK4 step map */
        for (j = 0; j < nC; j++) if (corner_gap(y_new, mv->corners[C[j]]) < 0.0) C[k++] = C[j];
        nC = k;
        if (min_gap(mv, y, C, nC) <= 0.0) {
            s = 0.0;
        } else {
            mv->nC = nC;
            memcpy(mv->C, C, sizeof C);
            s = touchdown_time(mv, rk4_m, y, 0.0, remaining, gap_after);
        }
        rk4_m(mv, y, s, 1, y_new);
        for (j = 0; j < 12; j++) y[j] = y_new[j];
        remaining -= s;
        impact(mv, y, C, nC, s <= 1e-12 * hs);
        events++;
        if (remaining <= 1e-15 * hs) break;
    }
    mv->fmode = FREE;
}

void mover_step(Mover *mv, const double currents[N_COILS], double h) {
    double hs = h / mv->n_sub, y[12];
    int k, j;
    set_currents(mv, currents);
    if (mv->mass) {
        for (j = 0; j < 6; j++) { y[j] = mv->q[j]; y[6 + j] = mv->qd[j]; }
        for (k = 0; k < mv->n_sub; k++) substep_m(mv, y, hs);
        for (j = 0; j < 6; j++) { mv->q[j] = y[j]; mv->qd[j] = y[6 + j]; }
    } else if (mv->rotating) {
        for (j = 0; j < 6; j++) { y[j] = mv->q[j]; y[6 + j] = mv->qd[j]; }
        for (k = 0; k < mv->n_sub; k++) substep(mv, y, 12, hs, rk4_g, 8);
        for (j = 0; j < 6; j++) { mv->q[j] = y[j]; mv->qd[j] = y[6 + j]; }
    } else {
        for (j = 0; j < 3; j++) { y[j] = mv->q[j]; y[3 + j] = mv->qd[j]; }
        for (k = 0; k < mv->n_sub; k++) substep(mv, y, 6, hs, rk4_t, 5);
        for (j = 0; j < 3; j++) { mv->q[j] = y[j]; mv->qd[j] = y[3 + j]; }
    }
}

/* --- outputs -------------------------------------------------------------------------------- */
void mover_twist(const Mover *mv, double twist[6]) {
    int j;
    for (j = 0; j < 3; j++) { twist[j] = mv->qd[j]; twist[3 + j] = 0.0; }
    if (mv->rotating) {
        double E[3][3], dc[3][3];
        angular_jacobian(mv->q + 3, E, dc);
        for (j = 0; j < 3; j++)
            twist[3 + j] = E[j][0] * mv->qd[3] + E[j][1] * mv->qd[4] + E[j][2] * mv->qd[5];
    }
}

void mover_coil_outputs(Mover *mv, double wrench[6], double emf[N_COILS]) {
    double gamma[6][N_COILS], twist[6];
    int k, j;
    wrench_model_matrix(&mv->model, mv->q, gamma);
    mover_twist(mv, twist);
    for (k = 0; k < 6; k++) {
        double s = 0.0;
        for (j = 0; j < N_COILS; j++) s += gamma[k][j] * mv->i[j];
        wrench[k] = s;
    }
    for (j = 0; j < N_COILS; j++) {
        double s = 0.0;
        for (k = 0; k < 6; k++) s += gamma[k][j] * twist[k];
        emf[j] = s;
    }
}

double mover_contact_force(Mover *mv) {
    double w[6], s = 0.0;
    int r;
    if (!mv->contact) return 0.0;
    if (mv->mass) {
        for (r = 0; r < mv->nT; r++) s += mv->lam[r];
        return s;
    }
    wrench_at(mv, mv->q, w);
    return fmax(0.0, mv->body.m * mv->body.g - w[2]);
}

/* --- the right-hand side the RK4 stages evaluate (Model Exchange: plant_me.c) --------------- */
void mover_hold_currents(Mover *mv, const double currents[N_COILS]) {
    set_currents(mv, currents);
}

int mover_derivative(Mover *mv, const double y[12], int zfree, double dy[12]) {
    double a[3];
    int j;
    if (mv->mass || mv->fmode) return 1;
    if (mv->rotating) {
        int mask[6];
        for (j = 0; j < 6; j++) mask[j] = mv->body.free[j];
        mask[2] = zfree;
        deriv_g(mv, y, mask, dy);
        return 0;
    }
    acc_t(mv, y[0], y[1], y[2], zfree, y[6], y[7], a);
    for (j = 0; j < 12; j++) dy[j] = 0.0;
    for (j = 0; j < 3; j++) { dy[j] = y[6 + j]; dy[6 + j] = a[j]; }
    return 0;
}

double mover_lift(Mover *mv, const double q[6]) {
    double w[6];
    wrench_at(mv, q, w);
    return w[2];
}
