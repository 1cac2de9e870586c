#include "dynamics.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "message.h"
#include "params.h"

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
    for (j = 0; j < 6; j++) mv->q[j] = q0[j];
    mv->z_free = body->free[2];
    mv->contact = mv->z_free && mv->q[2] == 0.0 && mv->qd[2] <= 0.0;
    mv->rotating = body->free[3] || body->free[4] || body->free[5];
    return 0;
}

/* --- forces ---------------------------------------------------------------------------- */
static void set_currents(Mover *mv, const double currents[N_COILS]) {
    int m, k, j;
    for (j = 0; j < N_COILS; j++) mv->i[j] = currents[j];
    if (mv->rotating) return;
    wrench_model_basis(&mv->model, mv->q + 3);
    for (m = 0; m < 2; m++)
        for (k = 0; k < 6; k++) {
            cplx s = c_make(0, 0);
            for (j = 0; j < N_COILS; j++) s = c_add(s, c_scale(mv->i[j], mv->model.G[m][k][j]));
            mv->Gi[m][k] = s;
        }
}

static void wrench_at(Mover *mv, const double q[6], double wrench[6]) {
    int k, j;
    if (!mv->rotating) {
        double k_ = mv->model.geo.k, ez = exp(-k_ * q[2]);
        cplx e0 = c_make(ez * cos(k_ * q[0]), ez * sin(k_ * q[0]));
        cplx e1 = c_make(ez * cos(k_ * q[1]), ez * sin(k_ * q[1]));
        for (k = 0; k < 6; k++) wrench[k] = c_add(c_mul(e0, mv->Gi[0][k]), c_mul(e1, mv->Gi[1][k])).re;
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
static void acc_t(const Mover *mv, double x, double y, double z, int zfree, double a[3]) {
    double k = mv->model.geo.k, ez = exp(-k * z), m = mv->body.m;
    double e0r = ez * cos(k * x), e0i = ez * sin(k * x);
    double e1r = ez * cos(k * y), e1i = ez * sin(k * y);
    const cplx *g0 = mv->Gi[0], *g1 = mv->Gi[1];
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
    acc_t(mv, x, y, z, zfree, a1);
    v2[0] = vx + h2 * a1[0]; v2[1] = vy + h2 * a1[1]; v2[2] = vz + h2 * a1[2];
    acc_t(mv, x + h2 * vx, y + h2 * vy, z + h2 * vz, zfree, a2);
    v3[0] = vx + h2 * a2[0]; v3[1] = vy + h2 * a2[1]; v3[2] = vz + h2 * a2[2];
    acc_t(mv, x + h2 * v2[0], y + h2 * v2[1], z + h2 * v2[2], zfree, a3);
    v4[0] = vx + h * a3[0]; v4[1] = vy + h * a3[1]; v4[2] = vz + h * a3[2];
    acc_t(mv, x + h * v3[0], y + h * v3[1], z + h * v3[2], zfree, a4);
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

/* --- contact ------------------------------------------------------------------------------ */
typedef void (*Rk4)(Mover *mv, const double *y, double h, int zfree, double *out);

static double z_after(Mover *mv, Rk4 rk4, const double *y, double s) {
    double out[12];
    rk4(mv, y, s, 1, out);
    return out[2];
}

/* The root of z(rk4(y, s)) on [a, b] by Brent's method (inverse quadratic or secant steps
 * inside a shrinking bracket, bisection when they do not progress), to the tolerance
 * xtol + rtol |s| of scipy's brentq as called by src/maglev. */
static double touchdown_time(Mover *mv, Rk4 rk4, const double *y, double a, double b) {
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

static int lift_off(Mover *mv) {
    double w[6];
    wrench_at(mv, mv->q, w);
    return w[2] > mv->body.m * mv->body.g;
}

/* One RK4 substep with contact; iv is the index of v_z in the state y (length n). */
static void substep(Mover *mv, double *y, int n, double hs, Rk4 rk4, int iv) {
    double remaining = hs, y_new[12];
    int j;
    while (remaining > 0.0) {
        int zfree, grazing;
        double s, vz, bounce;
        if (mv->contact && lift_off(mv)) mv->contact = 0;
        zfree = mv->z_free && !mv->contact;
        rk4(mv, y, remaining, zfree, y_new);
        if (!zfree || y_new[2] >= 0.0) {
            for (j = 0; j < n; j++) y[j] = y_new[j];
            return;
        }
        s = touchdown_time(mv, rk4, y, 0.0, remaining);
        rk4(mv, y, s, 1, y_new);
        for (j = 0; j < n; j++) y[j] = y_new[j];
        remaining -= s;
        grazing = s <= 1e-12 * hs;              /* already on the surface: no second bounce */
        vz = y[iv];
        mv->v_impact = fabs(vz);
        mv->touchdowns++;
        y[2] = 0.0;
        bounce = -mv->body.restitution * vz;
        if (bounce > REST_SPEED && !grazing) {
            y[iv] = bounce;
        } else {
            y[iv] = 0.0;
            mv->contact = 1;
        }
        if (remaining <= 1e-15 * hs) break;
    }
}

void mover_step(Mover *mv, const double currents[N_COILS], double h) {
    double hs = h / mv->n_sub, y[12];
    int k, j;
    set_currents(mv, currents);
    if (mv->rotating) {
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
