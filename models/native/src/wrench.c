#include "wrench.h"

#include <math.h>
#include <stdlib.h>

#include "constants.h"   /* SERIES, BASIS_KEEP, DECAY_SERIES, MAX_DEGREE, TILT_* */

void rotation(double roll, double pitch, double yaw, double R[3][3]) {
    double cr = cos(roll), sr = sin(roll), cp = cos(pitch), sp = sin(pitch);
    double cy = cos(yaw), sy = sin(yaw);
    R[0][0] = cy * cp; R[0][1] = cy * sp * sr - sy * cr; R[0][2] = cy * sp * cr + sy * sr;
    R[1][0] = sy * cp; R[1][1] = sy * sp * sr + cy * cr; R[1][2] = sy * sp * cr - cy * sr;
    R[2][0] = -sp;     R[2][1] = cp * sr;                R[2][2] = cp * cr;
}

static void add_bar(Geometry *geo, int *n, double bx, double by, double hx, double hy,
                    double dx, double dy, double h) {
    double *c = geo->centre[*n], *hh = geo->half[*n], *d = geo->direction[*n];
    c[0] = bx; c[1] = by; c[2] = h / 2;
    hh[0] = hx; hh[1] = hy; hh[2] = h / 2;
    d[0] = dx; d[1] = dy; d[2] = 0.0;
    (*n)++;
}

/* Gauss-Legendre nodes t and weights wt on [-1, 1] (Newton on P_n from the Chebyshev
 * guess; numpy's leggauss to a few ulps) */
static void gauss_legendre(int n, double *t, double *wt) {
    int i, it, j;
    for (i = 0; i < n; i++) {
        double x = cos(PI * (i + 0.75) / (n + 0.5)), dp = 1.0;
        for (it = 0; it < 100; it++) {
            double p0 = 1.0, p1 = x, dx;
            for (j = 2; j <= n; j++) {
                double p2 = ((2 * j - 1) * x * p1 - (j - 1) * p0) / j;
                p0 = p1;
                p1 = p2;
            }
            if (n == 1) p1 = x, p0 = 1.0;
            dp = n * (x * p1 - p0) / (x * x - 1);
            dx = p1 / dp;
            x -= dx;
            if (fabs(dx) < 1e-17) break;
        }
        t[n - 1 - i] = x;                       /* ascending, as numpy */
        wt[n - 1 - i] = 2 / ((1 - x * x) * dp * dp);
    }
}

static void add_seg(Geometry *geo, int *n, double sx, double sy, double hx, double hy,
                    double dx, double dy, int radial, double wq, double h) {
    add_bar(geo, n, sx, sy, hx, hy, dx, dy, h);
    geo->radial[*n - 1] = radial;
    geo->weight[*n - 1] = wq;
}

/* nested turns: per coil and Gauss-Legendre node xi the 4 segments of the rectangle with
 * half sides s/2 + xi, L/2 + xi (src/maglev/geometry.py mover_turns) */
static void turns_init(Geometry *geo, const MotorParams *p, const double ux[4],
                       const double uy[4]) {
    double tau = p->tau, L = p->L_side, c = p->c_bundle, s = p->side_spacing, h = p->h_coil;
    double pitch = 4 * tau / 3, t[TURN_NODES], wt[TURN_NODES];
    int unit, j, q, n = 0;
    gauss_legendre(TURN_NODES, t, wt);
    for (unit = 0; unit < 4; unit++) {
        int along_y = unit == 0 || unit == 2;
        for (j = 1; j <= 3; j++) {
            double off = (j - 2) * pitch;
            for (q = 0; q < TURN_NODES; q++) {
                double xi = (c / 2) * t[q], wq = (c / 2) * wt[q];
                double a = s / 2 + xi, b = L / 2 + xi;
                if (along_y) {
                    double xc = ux[unit] + off, yc = uy[unit];
                    add_seg(geo, &n, xc + a, yc, 0, b, 0, 1, 0, wq, h);     /* right side */
                    add_seg(geo, &n, xc, yc + b, a, 0, -1, 0, 1, wq, h);    /* far end */
                    add_seg(geo, &n, xc - a, yc, 0, b, 0, -1, 0, wq, h);    /* left side */
                    add_seg(geo, &n, xc, yc - b, a, 0, 1, 0, 1, wq, h);     /* near end */
                } else {
                    double xc = ux[unit], yc = uy[unit] + off;
                    add_seg(geo, &n, xc, yc - a, b, 0, 1, 0, 1, wq, h);     /* near side */
                    add_seg(geo, &n, xc + b, yc, 0, a, 0, 1, 0, wq, h);     /* right end */
                    add_seg(geo, &n, xc, yc + a, b, 0, -1, 0, 1, wq, h);    /* far side */
                    add_seg(geo, &n, xc - b, yc, 0, a, 0, -1, 0, wq, h);    /* left end */
                }
            }
        }
    }
    geo->n_seg = n;
    geo->per_coil = 4 * TURN_NODES;
    geo->turns = 1;
}

/* the plane waves of the Halbach table up to p->halbach_order (src/maglev/field.py
 * halbach_waves and _waves: a term cos(mkx) cos(nky) is two waves (m, +-n) of half its
 * amplitude, one if m or n is 0; the ordered pairs (n, m) then (m, n)) */
static void halbach_init(Geometry *geo, const MotorParams *p, double k, double B0) {
    int j, o, nw = 0, order = p->halbach_order;
    for (j = 0; j < HALBACH_N_MODES; j++) {
        const HalbachMode *md = &HALBACH_MODES[j];
        int pairs[2][2];
        if (md->m * md->m + md->n * md->n > order * order) continue;
        pairs[0][0] = md->n; pairs[0][1] = md->m; pairs[1][0] = md->m; pairs[1][1] = md->n;
        for (o = 0; o < 2; o++) {
            int a = pairs[o][0], bb = pairs[o][1], sgn;
            double r = a && bb ? md->a / 2 : md->a;
            for (sgn = 1; sgn >= (a && bb ? -1 : 1); sgn -= 2) {
                int c2 = sgn * bb;
                double kap = k * hypot(a, c2), A = B0 * r;
                geo->w[nw][0] = c_make(0, a * k);
                geo->w[nw][1] = c_make(0, c2 * k);
                geo->w[nw][2] = c_make(-kap, 0);
                geo->b[nw][0] = c_make(0, -(A * (a * k / kap)));
                geo->b[nw][1] = c_make(0, -(A * (c2 * k / kap)));
                geo->b[nw][2] = c_make(A, 0);
                geo->ia[nw] = a;
                geo->ib[nw] = c2;
                nw++;
            }
        }
    }
    geo->n_waves = nw;
}

/* the waves' decay groups (equal kappa = -Re w_z, bit for bit, in order of first
 * appearance), the largest harmonic, |w| and the conductors' reach |s| (for the bounds) */
static void geometry_groups(Geometry *geo) {
    int m, g, a;
    geo->n_groups = 0;
    geo->n_harm = 1;
    geo->kappa_max = geo->w_max = geo->s_max = 0.0;
    for (m = 0; m < geo->n_waves; m++) {
        double kap = -geo->w[m][2].re, ww = 0.0;
        int ha = abs(geo->ia[m]), hb = abs(geo->ib[m]);
        for (g = 0; g < geo->n_groups && geo->kappa[g] != kap; g++) {}
        if (g == geo->n_groups) {
            geo->kappa[geo->n_groups++] = kap;
            geo->kappa[geo->n_groups] = 0.0;          /* the even pad of decays */
        }
        geo->group[m] = g;
        if (kap > geo->kappa_max) geo->kappa_max = kap;
        if (ha + 1 > geo->n_harm) geo->n_harm = ha + 1;
        if (hb + 1 > geo->n_harm) geo->n_harm = hb + 1;
        for (a = 0; a < 3; a++) ww += c_abs(geo->w[m][a]) * c_abs(geo->w[m][a]);
        if (sqrt(ww) > geo->w_max) geo->w_max = sqrt(ww);
    }
    for (m = 0; m < geo->n_seg; m++) {
        double ss = 0.0;
        for (a = 0; a < 3; a++) {
            double r = fabs(geo->centre[m][a]) + geo->half[m][a];
            ss += r * r;
        }
        if (sqrt(ss) > geo->s_max) geo->s_max = sqrt(ss);
    }
}

/* 4 units x 3 coils x 4 bars, coil-major; the layout of src/maglev/geometry.py */
void geometry_init(Geometry *geo, const MotorParams *p) {
    const double ux[4] = {0.0, p->X0, 0.0, -p->X0}, uy[4] = {p->Y0, 0.0, -p->Y0, 0.0};
    double tau = p->tau, L = p->L_side, c = p->c_bundle, s = p->side_spacing, h = p->h_coil;
    double pitch = 4 * tau / 3, k = motor_k(p), B0 = motor_B0(p);
    int unit, j, n = 0;
    for (unit = 0; unit < 4; unit++) {
        int along_y = unit == 0 || unit == 2;      /* A and C: straight sides along y */
        for (j = 1; j <= 3; j++) {
            double off = (j - 2) * pitch;
            if (along_y) {
                double xc = ux[unit] + off, yc = uy[unit];
                add_bar(geo, &n, xc + s / 2, yc, c / 2, L / 2, 0, 1, h);     /* right side */
                add_bar(geo, &n, xc, yc + L / 2, s / 2, c / 2, -1, 0, h);    /* far end */
                add_bar(geo, &n, xc - s / 2, yc, c / 2, L / 2, 0, -1, h);    /* left side */
                add_bar(geo, &n, xc, yc - L / 2, s / 2, c / 2, 1, 0, h);     /* near end */
            } else {
                double xc = ux[unit], yc = uy[unit] + off;
                add_bar(geo, &n, xc, yc - s / 2, L / 2, c / 2, 1, 0, h);     /* near side */
                add_bar(geo, &n, xc + L / 2, yc, c / 2, s / 2, 0, 1, h);     /* right end */
                add_bar(geo, &n, xc, yc + s / 2, L / 2, c / 2, -1, 0, h);    /* far side */
                add_bar(geo, &n, xc - L / 2, yc, c / 2, s / 2, 0, -1, h);    /* left end */
            }
        }
    }
    geo->n_seg = N_BARS;
    geo->per_coil = 4;
    geo->turns = 0;
    if (p->coil_model == COIL_TURNS) turns_init(geo, p, ux, uy);
    geo->scale = p->n_turns / (c * h);
    geo->k = k;
    if (p->field_model == FIELD_HALBACH) {
        halbach_init(geo, p, k, B0);
    } else {
        geo->n_waves = 2;
        /* w_0 = (ik, 0, -k), w_1 = (0, ik, -k); b_0 = B0 (-i, 0, 1), b_1 = B0 (0, -i, 1) */
        geo->w[0][0] = c_make(0, k); geo->w[0][1] = c_make(0, 0); geo->w[0][2] = c_make(-k, 0);
        geo->w[1][0] = c_make(0, 0); geo->w[1][1] = c_make(0, k); geo->w[1][2] = c_make(-k, 0);
        geo->b[0][0] = c_make(0, -B0); geo->b[0][1] = c_make(0, 0); geo->b[0][2] = c_make(B0, 0);
        geo->b[1][0] = c_make(0, 0); geo->b[1][1] = c_make(0, -B0); geo->b[1][2] = c_make(B0, 0);
        geo->ia[0] = 1; geo->ib[0] = 0; geo->ia[1] = 0; geo->ib[1] = 1;
    }
    geometry_groups(geo);
}

/* Integrals over [c - d, c + d] of e^{u s} (j0) and s e^{u s} (j1), complex u. Near u d = 0
 * the Taylor series of sinh(x)/x and its derivative, which do not cancel. */
static void box_moments(cplx u, double c, double d, cplx *j0, cplx *j1) {
    cplx x = c_scale(d, u);
    if (c_abs(x) < SERIES) {
        cplx x2 = c_mul(x, x), one = c_make(1, 0), f, g, e;
        /* f = 1 + x2/6 (1 + x2/20 (1 + x2/42 (1 + x2/72 (1 + x2/110)))) */
        f = c_add(one, c_scale(1.0 / 110, x2));
        f = c_add(one, c_mul(c_scale(1.0 / 72, x2), f));
        f = c_add(one, c_mul(c_scale(1.0 / 42, x2), f));
        f = c_add(one, c_mul(c_scale(1.0 / 20, x2), f));
        f = c_add(one, c_mul(c_scale(1.0 / 6, x2), f));
        /* g = x/3 (1 + x2/10 (1 + x2/28 (1 + x2/54 (1 + x2/88)))) */
        g = c_add(one, c_scale(1.0 / 88, x2));
        g = c_add(one, c_mul(c_scale(1.0 / 54, x2), g));
        g = c_add(one, c_mul(c_scale(1.0 / 28, x2), g));
        g = c_add(one, c_mul(c_scale(1.0 / 10, x2), g));
        g = c_mul(c_scale(1.0 / 3, x), g);
        e = c_scale(2 * d, c_exp(c_scale(c, u)));
        *j0 = c_mul(e, f);
        *j1 = c_mul(e, c_add(c_scale(c, f), c_scale(d, g)));
    } else {
        double cp = c + d, cm = c - d;
        cplx ep = c_exp(c_scale(cp, u)), em = c_exp(c_scale(cm, u));
        *j0 = c_div(c_sub(ep, em), u);
        *j1 = c_div(c_sub(c_sub(c_scale(cp, ep), c_scale(cm, em)), *j0), u);
    }
}

void wrench_basis(const Geometry *geo, double R[3][3], cplx G[][6][N_COILS]) {
    int m, bar, a, i, k;
    for (m = 0; m < geo->n_waves; m++) {
        cplx u[3], bR[3];               /* u = R^T w_m, bR = R^T b_m */
        const cplx *b = geo->b[m];
        for (a = 0; a < 3; a++) {
            u[a] = bR[a] = c_make(0, 0);
            for (i = 0; i < 3; i++) {
                u[a] = c_add(u[a], c_scale(R[i][a], geo->w[m][i]));
                bR[a] = c_add(bR[a], c_scale(R[i][a], b[i]));
            }
        }
        for (k = 0; k < 6; k++)
            for (i = 0; i < N_COILS; i++) G[m][k][i] = c_make(0, 0);
        for (bar = 0; bar < geo->n_seg; bar++) {
            const double *d = geo->direction[bar];
            cplx j0[3], j1[3], i0, i1[3], r_dot_b, out[6];
            double dw[3], s_dot_d_re = 0, s_dot_d_im = 0;
            for (a = 0; a < 3; a++)
                if (geo->turns && a == geo->radial[bar]) {   /* the node across the bundle */
                    double cc = geo->centre[bar][a];
                    j0[a] = c_scale(geo->weight[bar], c_exp(c_scale(cc, u[a])));
                    j1[a] = c_scale(cc, j0[a]);
                } else {
                    box_moments(u[a], geo->centre[bar][a], geo->half[bar][a], &j0[a], &j1[a]);
                }
            i0 = c_mul(c_mul(j0[0], j0[1]), j0[2]);               /* int e^{u.s} ds */
            i1[0] = c_mul(c_mul(j1[0], j0[1]), j0[2]);            /* int s e^{u.s} ds */
            i1[1] = c_mul(c_mul(j0[0], j1[1]), j0[2]);
            i1[2] = c_mul(c_mul(j0[0], j0[1]), j1[2]);
            for (a = 0; a < 3; a++) dw[a] = R[a][0] * d[0] + R[a][1] * d[1] + R[a][2] * d[2];
            /* force: scale i0 (R d) x b_m */
            {
                cplx sc = c_scale(geo->scale, i0);
                out[0] = c_mul(sc, c_sub(c_scale(dw[1], b[2]), c_scale(dw[2], b[1])));
                out[1] = c_mul(sc, c_sub(c_scale(dw[2], b[0]), c_scale(dw[0], b[2])));
                out[2] = c_mul(sc, c_sub(c_scale(dw[0], b[1]), c_scale(dw[1], b[0])));
            }
            /* torque about the origin: scale ((R d) int (R s).b - b int (s.d)) */
            r_dot_b = c_add(c_add(c_mul(i1[0], bR[0]), c_mul(i1[1], bR[1])),
                            c_mul(i1[2], bR[2]));
            for (a = 0; a < 3; a++) {
                s_dot_d_re += i1[a].re * d[a];
                s_dot_d_im += i1[a].im * d[a];
            }
            for (a = 0; a < 3; a++) {
                cplx t = c_sub(c_scale(dw[a], r_dot_b),
                               c_mul(b[a], c_make(s_dot_d_re, s_dot_d_im)));
                out[3 + a] = c_scale(geo->scale, t);
            }
            for (k = 0; k < 6; k++)
                G[m][k][bar / geo->per_coil] = c_add(G[m][k][bar / geo->per_coil], out[k]);
        }
    }
}

static void tilt_majorant(double ws, double *c);
static void tilt_reach(const double *c, double *reach);
static void tilt_groups(WrenchModel *wm);

void wrench_model_init(WrenchModel *wm, const MotorParams *p) {
    geometry_init(&wm->geo, p);
    wm->cached = 0;
    wm->xy_held = 0;
    wm->plane = 0;
    wm->has_z = 0;
    wm->tilt_free[0] = wm->tilt_free[1] = wm->tilt_free[2] = 0;
    wm->tilt = 0;
    wm->tilt_Di_builds = -1;
    wm->tilt_degree = -1;
    wm->tilt_builds = 0;
    {
        double c[TILT_TERMS];
        tilt_majorant(wm->geo.w_max * wm->geo.s_max, c);
        tilt_reach(c, wm->tilt_c);
    }
    if (wm->geo.n_waves != 2 && wm->geo.n_groups <= TILT_GROUPS) tilt_groups(wm);
}

/* |R' - R| <= 3 eps (eps: the largest entry of R' - R) moves u = R^T w by <= 3 eps |w| and
 * R d, R^T b by <= 3 eps |d|, |b|: every term of G_m(R') is within
 * 3 eps (|w| |s|max + 2) (1 + that) of G_m(R)'s, relative: BASIS_KEEP */

void wrench_model_basis(WrenchModel *wm, const double attitude[3]) {
    double R[3][3], eps = 0.0;
    int m, k, i;
    if (wm->cached && attitude[0] == wm->attitude[0] && attitude[1] == wm->attitude[1] &&
        attitude[2] == wm->attitude[2])
        return;
    rotation(attitude[0], attitude[1], attitude[2], R);
    if (wm->cached) {
        for (m = 0; m < 3; m++)
            for (k = 0; k < 3; k++) eps = fmax(eps, fabs(R[m][k] - wm->R[m][k]));
        if (3 * eps * (wm->geo.w_max * wm->geo.s_max + 2) <= BASIS_KEEP) return;
    }
    wrench_basis(&wm->geo, R, wm->G);
    for (m = 0; m < 3; m++) {
        wm->attitude[m] = attitude[m];
        for (k = 0; k < 3; k++) wm->R[m][k] = R[m][k];
    }
    wm->cached = 1;
    wm->plane = 0;
    if (wm->geo.n_waves != 2) return;
    /* Re(e G) = Re(e) Re(G) - Im(e) Im(G): one real product per evaluation */
    for (m = 0; m < 2; m++)
        for (k = 0; k < 6; k++)
            for (i = 0; i < N_COILS; i++) {
                wm->Gr[2 * m][k * N_COILS + i] = wm->G[m][k][i].re;
                wm->Gr[2 * m + 1][k * N_COILS + i] = -wm->G[m][k][i].im;
            }
}

/* --- Halbach fast paths ------------------------------------------------------------------ */
/* t[a] = e^{i a k x} for a < n: libm at a = 0 mod 8 (the closed form's argument (a k) x),
 * between them t[8q] t[r] with t[r] = t[r-1] t[1]: at most 7 products from libm values */
static void axis_table(double k, double x, int n, cplx *t) {
    int a;
    t[0] = c_make(1.0, 0.0);
    for (a = 1; a < n; a++) {
        int r = a % 8;
        if (r == 0 || a == 1) t[a] = c_make(cos((a * k) * x), sin((a * k) * x));
        else if (a < 8) t[a] = c_mul(t[a - 1], t[1]);
        else t[a] = c_mul(t[a - r], t[r]);
    }
}

/* e^{i (a k x + b k y)} of wave m from the tables of x and y */
static cplx plane_phase(const Geometry *geo, const cplx *X, const cplx *Y, int m) {
    int a = geo->ia[m], b = geo->ib[m];
    cplx ex = X[a < 0 ? -a : a], ey = Y[b < 0 ? -b : b];
    if (a < 0) ex.im = -ex.im;
    if (b < 0) ey.im = -ey.im;
    return c_mul(ex, ey);
}

/* A[g] = Re sum_{m in g} e^{i (a k x + b k y)} G_m, the waves in order */
static void plane_build(WrenchModel *wm, double x, double y) {
    const Geometry *geo = &wm->geo;
    cplx X[MAX_HARM], Y[MAX_HARM];
    int m, g, j;
    axis_table(geo->k, x, geo->n_harm, X);
    axis_table(geo->k, y, geo->n_harm, Y);
    for (g = 0; g < geo->n_groups; g++)
        for (j = 0; j < 6 * N_COILS; j++) wm->A[g][j] = 0.0;
    for (m = 0; m < geo->n_waves; m++) {
        cplx e = plane_phase(geo, X, Y, m);
        const cplx *G = &wm->G[m][0][0];
        double *A = wm->A[geo->group[m]];
        for (j = 0; j < 6 * N_COILS; j++) A[j] += e.re * G[j].re - e.im * G[j].im;
    }
    wm->plane = 1;
    wm->has_moments = 0;
    wm->plane_xy[0] = x;
    wm->plane_xy[1] = y;
}

/* c[u] += a[u] s for u < n, n a multiple of 8: each entry one product and one sum, as a
 * plain loop; the fixed inner count and restrict let -O2 use vector instructions */
static void axpy8(double *restrict c, const double *restrict a, double s, int n) {
    int g, u;
    for (g = 0; g < n; g += 8)
        for (u = 0; u < 8; u++) c[g + u] += a[g + u] * s;
}

static int on_plane(const WrenchModel *wm, const double *q) {
    return wm->plane && q[0] == wm->plane_xy[0] && q[1] == wm->plane_xy[1];
}

static const double INV[MAX_DEGREE + 1] = {0.0, 1.0 / 1, 1.0 / 2, 1.0 / 3, 1.0 / 4, 1.0 / 5,
    1.0 / 6, 1.0 / 7, 1.0 / 8, 1.0 / 9, 1.0 / 10, 1.0 / 11, 1.0 / 12, 1.0 / 13, 1.0 / 14,
    1.0 / 15, 1.0 / 16};

/* the series degree N for |x| <= t: the first with t^(N+1)/(N+1)! <= 2^-56 (x e^t: within
 * 2^-55 of exp(x) relative for t <= 1/8, before rounding) */
static int series_degree(double t) {
    int n = 1;
    double term = t * t * INV[2];
    while (term > 0x1p-56 && n < MAX_DEGREE - 1) {
        n++;
        term *= t * INV[n + 1];
    }
    return n;
}

/* s[g] = 1 + x[g] s[g] inv for g < n, n even (vector instructions at -O2) */
static void horner_step(double *restrict s, const double *restrict x, double inv, int n) {
    int g, u;
    for (g = 0; g < n; g += 2)
        for (u = 0; u < 2; u++) s[g + u] = 1.0 + x[g + u] * s[g + u] * inv;
}

/* ez[g] = exp(-kappa_g z): ez_ref's where z = z_ref, a series from them near it, else libm */
static void decays(const WrenchModel *wm, double z, double *ez) {
    const Geometry *geo = &wm->geo;
    double d = z - wm->z_ref, t = geo->kappa_max * fabs(d);
    int g, r, n;
    if (!wm->has_z || !(t <= DECAY_SERIES)) {
        for (g = 0; g < geo->n_groups; g++) ez[g] = exp(-geo->kappa[g] * z);
        return;
    }
    if (d == 0.0) {
        for (g = 0; g < geo->n_groups; g++) ez[g] = wm->ez_ref[g];
        return;
    }
    n = series_degree(t);
    {
        double x[MAX_WAVES + 1], s[MAX_WAVES + 1];
        int ng = (geo->n_groups + 1) / 2 * 2;     /* kappa is 0 beyond: 2 at a time */
        for (g = 0; g < ng; g++) {
            x[g] = -geo->kappa[g] * d;
            s[g] = 1.0;
        }
        for (r = n; r >= 1; r--) horner_step(s, x, INV[r], ng);   /* every group at once */
        for (g = 0; g < geo->n_groups; g++) ez[g] = wm->ez_ref[g] * s[g];
    }
}

/* z_ref = z (libm) unless z is it, or (near) within the series' reach of it */
static void decay_ref(WrenchModel *wm, double z, int near) {
    const Geometry *geo = &wm->geo;
    int g;
    if (wm->has_z && (z == wm->z_ref
                      || (near && geo->kappa_max * fabs(z - wm->z_ref) <= DECAY_SERIES)))
        return;
    for (g = 0; g < geo->n_groups; g++) wm->ez_ref[g] = exp(-geo->kappa[g] * z);
    wm->z_ref = z;
    wm->has_z = 1;
}

/* the plane's z moments at z_ref = z: B_n = sum_g e^{-kappa_g z} (-kappa_g)^n A_g, so that
 * Gamma(z_ref + d) = sum_n d^n / n! B_n (the decays' series, summed over the groups first) */
static void moments_build(WrenchModel *wm, double z) {
    const Geometry *geo = &wm->geo;
    double c[MAX_WAVES];
    int g, j, n;
    for (g = 0; g < geo->n_groups; g++) c[g] = wm->ez_ref[g] = exp(-geo->kappa[g] * z);
    wm->z_ref = z;
    wm->has_z = 1;
    for (n = 0; n <= MOMENTS; n++) {
        for (j = 0; j < 6 * N_COILS; j++) wm->B[n][j] = 0.0;
        for (g = 0; g < geo->n_groups; g++) axpy8(wm->B[n], wm->A[g], c[g], 6 * N_COILS);
        for (g = 0; g < geo->n_groups; g++) c[g] = c[g] * -geo->kappa[g];
    }
    wm->has_moments = 1;
}

/* the moments' reach: kappa_max |z - z_ref| <= DECAY_SERIES */
static int moments_near(const WrenchModel *wm, double z) {
    return wm->has_moments && wm->geo.kappa_max * fabs(z - wm->z_ref) <= DECAY_SERIES;
}

/* the series degree at z (0 at z_ref) */
static int moments_degree(const WrenchModel *wm, double z) {
    double d = z - wm->z_ref;
    int n = d == 0.0 ? 0 : series_degree(wm->geo.kappa_max * fabs(d));
    return n < MOMENTS ? n : MOMENTS;
}

/* out[k] = sum_n d^n / n! M[n][k] for k < w by Horner, d = z - z_ref */
static void moments_eval(const WrenchModel *wm, const double (*M)[6 * N_COILS], int w, double z,
                         double *out) {
    double d = z - wm->z_ref;
    int n = moments_degree(wm, z), k;
    for (k = 0; k < w; k++) out[k] = M[n][k];
    for (n = n - 1; n >= 0; n--) {
        double f = d * INV[n + 1];
        for (k = 0; k < w; k++) out[k] = M[n][k] + f * out[k];
    }
}

/* x, y held, far from z_ref: Gamma = sum_g e^{-kappa_g z} A_g by libm, then Gamma i */
static void plane_direct(const WrenchModel *wm, double z, const double *i, double *gamma) {
    const Geometry *geo = &wm->geo;
    double acc[6 * N_COILS];
    int g, j;
    for (j = 0; j < 6 * N_COILS; j++) acc[j] = 0.0;
    for (g = 0; g < geo->n_groups; g++)
        axpy8(acc, wm->A[g], exp(-geo->kappa[g] * z), 6 * N_COILS);
    if (!i) {
        for (j = 0; j < 6 * N_COILS; j++) gamma[j] = acc[j];
        return;
    }
    for (g = 0; g < 6; g++) {
        double s = 0.0;
        for (j = 0; j < N_COILS; j++) s += acc[g * N_COILS + j] * i[j];
        gamma[g] = s;
    }
}

void wrench_model_currents(WrenchModel *wm, const double q[6], const double i[N_COILS]) {
    int m, k, j, n;
    wrench_model_basis(wm, q + 3);
    for (j = 0; j < N_COILS; j++) wm->i[j] = i[j];
    if (wm->xy_held) {
        if (!on_plane(wm, q)) plane_build(wm, q[0], q[1]);
        if (!moments_near(wm, q[2])) moments_build(wm, q[2]);
        for (n = 0; n <= MOMENTS; n++)        /* D_n = B_n i, each row from 0, j in order */
            for (k = 0; k < 6; k++) {
                double s = 0.0;
                for (j = 0; j < N_COILS; j++) s += wm->B[n][k * N_COILS + j] * i[j];
                wm->D[n][k] = s;
            }
        return;
    }
    decay_ref(wm, q[2], 0);          /* the step's stages are near: short series */
    for (m = 0; m < wm->geo.n_waves; m++)
        for (k = 0; k < 6; k++) {
            cplx s = c_make(0, 0);
            for (j = 0; j < N_COILS; j++) s = c_add(s, c_scale(i[j], wm->G[m][k][j]));
            wm->Gi[m][k] = s;
        }
}

void wrench_model_held(const WrenchModel *wm, const double p[3], int n, double *out) {
    const Geometry *geo = &wm->geo;
    double ez[MAX_WAVES], s[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    int k, m;
    if (wm->xy_held) {
        double w[6 * N_COILS];
        if (!wm->plane) {                     /* no currents held yet */
            for (k = 0; k < n; k++) out[k] = 0.0;
            return;
        }
        if (moments_near(wm, p[2])) moments_eval(wm, (const double (*)[6 * N_COILS])wm->D, n,
                                                 p[2], w);
        else plane_direct(wm, p[2], wm->i, w);
        for (k = 0; k < n; k++) out[k] = w[k];
        return;
    }
    decays(wm, p[2], ez);
    {
        cplx X[MAX_HARM], Y[MAX_HARM];
        axis_table(geo->k, p[0], geo->n_harm, X);
        axis_table(geo->k, p[1], geo->n_harm, Y);
        for (m = 0; m < geo->n_waves; m++) {
            cplx e = c_scale(ez[geo->group[m]], plane_phase(geo, X, Y, m));
            for (k = 0; k < n; k++) s[k] += e.re * wm->Gi[m][k].re - e.im * wm->Gi[m][k].im;
        }
    }
    for (k = 0; k < n; k++) out[k] = s[k];
}

/* Halbach: Gamma from the plane's groups (x, y held there) or from every wave */
static void matrix_halbach(WrenchModel *wm, const double q[6], double *gamma) {
    const Geometry *geo = &wm->geo;
    double ez[MAX_WAVES];
    int j, m;
    if (wm->xy_held && !on_plane(wm, q)) plane_build(wm, q[0], q[1]);
    if (on_plane(wm, q)) {
        if (!moments_near(wm, q[2])) moments_build(wm, q[2]);
        moments_eval(wm, (const double (*)[6 * N_COILS])wm->B, 6 * N_COILS, q[2], gamma);
        return;
    }
    decay_ref(wm, q[2], 1);
    decays(wm, q[2], ez);
    for (j = 0; j < 6 * N_COILS; j++) gamma[j] = 0.0;
    {
        cplx X[MAX_HARM], Y[MAX_HARM];
        axis_table(geo->k, q[0], geo->n_harm, X);
        axis_table(geo->k, q[1], geo->n_harm, Y);
        for (m = 0; m < geo->n_waves; m++) {
            cplx e = c_scale(ez[geo->group[m]], plane_phase(geo, X, Y, m));
            const cplx *G = &wm->G[m][0][0];
            for (j = 0; j < 6 * N_COILS; j++) gamma[j] += e.re * G[j].re - e.im * G[j].im;
        }
    }
}

/* --- the tilting basis (wrench.py: rotations free, x, y held) ------------------------------
 * In the mover frame Gamma depends on R only through u_m = R^T w_m (b_m = f_m w_m); around a
 * reference attitude it is a Taylor series ("TPS") in the free angles' deviations, summed
 * over the plane's waves per decay group; world Gamma = blockdiag(R, R) times it. The degree
 * at an evaluation is the first whose majorant remainder is <= TILT_TAIL (wrench.py). */

/* monomials of degree <= n in the variables free[], graded (by degree, then the first
 * exponent down, then the second); with_triples: the products' (g, a, b), by g then a */
static void tps_tables(Tps *t, const int free[3], int n, int with_triples) {
    int d, a, b, g, h, v;
    t->n = 0;
    for (d = 0; d <= n; d++) {
        for (a = d; a >= 0; a--)
            for (b = d - a; b >= 0; b--) {
                int e[3];
                e[0] = a; e[1] = b; e[2] = d - a - b;
                if ((!free[0] && e[0]) || (!free[1] && e[1]) || (!free[2] && e[2])) continue;
                for (v = 0; v < 3; v++) t->exps[t->n][v] = e[v];
                t->deg[t->n] = d;
                t->n++;
            }
        t->upto[d] = t->n;
    }
    for (g = 0; g < t->n; g++) {
        const int *e = t->exps[g];
        t->parent[g] = t->var[g] = 0;
        for (v = 0; v < 3; v++) {
            int f[3];
            f[0] = e[0]; f[1] = e[1]; f[2] = e[2];
            f[v]++;
            t->plus[g][v] = -1;
            for (h = 0; h < t->n; h++)
                if (t->exps[h][0] == f[0] && t->exps[h][1] == f[1] && t->exps[h][2] == f[2])
                    t->plus[g][v] = h;
        }
        if (g == 0) continue;
        for (v = 0; v < 3 && e[v] == 0; v++) {}
        t->var[g] = v;
        for (h = 0; h < g; h++)
            if (t->plus[h][v] == g) t->parent[g] = h;
    }
    t->n_triples = 0;
    if (!with_triples) return;
    for (g = 0; g < t->n; g++)
        for (a = 0; a <= g; a++) {
            const int *e = t->exps[g], *f = t->exps[a];
            if (f[0] > e[0] || f[1] > e[1] || f[2] > e[2]) continue;
            for (b = 0; b < t->n; b++)
                if (t->exps[b][0] == e[0] - f[0] && t->exps[b][1] == e[1] - f[1]
                    && t->exps[b][2] == e[2] - f[2]) break;
            t->triples[t->n_triples][0] = g;
            t->triples[t->n_triples][1] = a;
            t->triples[t->n_triples][2] = b;
            t->n_triples++;
        }
}

/* c = a b truncated (complex), each coefficient summed from 0 over the triples in order */
static void tps_mul(const Tps *t, const cplx *a, const cplx *b, cplx *c) {
    int g, r;
    for (g = 0; g < t->n; g++) c[g] = c_make(0, 0);
    for (r = 0; r < t->n_triples; r++) {
        const int *tr = t->triples[r];
        c[tr[0]] = c_add(c[tr[0]], c_mul(a[tr[1]], b[tr[2]]));
    }
}

static void tps_mul_real(const Tps *t, const double *a, const double *b, double *c) {
    int g, r;
    for (g = 0; g < t->n; g++) c[g] = 0.0;
    for (r = 0; r < t->n_triples; r++) {
        const int *tr = t->triples[r];
        c[tr[0]] += a[tr[1]] * b[tr[2]];
    }
}

static double inv_fact(int n) {
    double f = 1.0;
    int r;
    for (r = 1; r <= n; r++) f = f * INV[r];
    return f;
}

/* cos and sin of phi + d_v as real TPS (constants if v is not a variable) */
static void trig_tps(const Tps *t, double phi, int v, double *cos_t, double *sin_t) {
    double c = cos(phi), s = sin(phi);
    const double cs[4] = {c, -s, -c, s}, sn[4] = {s, c, -s, -c};
    int g;
    for (g = 0; g < t->n; g++) cos_t[g] = sin_t[g] = 0.0;
    cos_t[0] = c;
    sin_t[0] = s;
    for (g = 1; g < t->n; g++) {
        int n = t->exps[g][v];
        if (n != t->deg[g]) continue;
        cos_t[g] = cs[n % 4] * inv_fact(n);
        sin_t[g] = sn[n % 4] * inv_fact(n);
    }
}

/* R(att + d) as real TPS, rotation()'s expressions */
static void rotation_tps(const Tps *t, const double att[3], double R[3][3][TILT_MONO]) {
    double tc[3][TILT_MONO], ts[3][TILT_MONO], a[TILT_MONO], b[TILT_MONO];
    const double *cr = tc[0], *sr = ts[0], *cp = tc[1], *sp = ts[1], *cy = tc[2], *sy = ts[2];
    int v, g;
    for (v = 0; v < 3; v++) trig_tps(t, att[v], v, tc[v], ts[v]);
    tps_mul_real(t, cy, cp, R[0][0]);
    tps_mul_real(t, cy, sp, a);
    tps_mul_real(t, a, sr, b);
    tps_mul_real(t, sy, cr, R[0][1]);
    for (g = 0; g < t->n; g++) R[0][1][g] = b[g] - R[0][1][g];
    tps_mul_real(t, a, cr, b);
    tps_mul_real(t, sy, sr, R[0][2]);
    for (g = 0; g < t->n; g++) R[0][2][g] = b[g] + R[0][2][g];
    tps_mul_real(t, sy, cp, R[1][0]);
    tps_mul_real(t, sy, sp, a);
    tps_mul_real(t, a, sr, b);
    tps_mul_real(t, cy, cr, R[1][1]);
    for (g = 0; g < t->n; g++) R[1][1][g] = b[g] + R[1][1][g];
    tps_mul_real(t, a, cr, b);
    tps_mul_real(t, cy, sr, R[1][2]);
    for (g = 0; g < t->n; g++) R[1][2][g] = b[g] - R[1][2][g];
    for (g = 0; g < t->n; g++) R[2][0][g] = -sp[g];
    tps_mul_real(t, cp, sr, R[2][1]);
    tps_mul_real(t, cp, cr, R[2][2]);
}

/* the Taylor coefficients c_n (n < TILT_TERMS) of exp(s + W (e^s - 1)) */
static void tilt_majorant(double ws, double *c) {
    double h[TILT_TERMS], f = ws;
    int n, k, r;
    h[0] = 0.0;
    h[1] = 1.0 + ws;
    for (r = 2; r < TILT_TERMS; r++) {
        f = f / r;
        h[r] = f;
    }
    c[0] = 1.0;
    for (n = 0; n < TILT_TERMS - 1; n++) {
        double s = 0.0;
        for (k = 0; k <= n; k++) s += (k + 1) * h[k + 1] * c[n - k];
        c[n + 1] = s / (n + 1);
    }
}

/* sum_{N < n < TILT_TERMS} c_n sigma^n, summed from the top */
static double tilt_tail(const double *c, double sigma, int N) {
    double terms[TILT_TERMS], p = 1.0, s = 0.0;
    int n;
    for (n = 0; n < TILT_TERMS; n++) {
        terms[n] = c[n] * p;
        p *= sigma;
    }
    for (n = TILT_TERMS - 1; n > N; n--) s += terms[n];
    return s;
}

/* sigma_N, N <= TILT_DEGREE: the remainder beyond degree N is <= TILT_TAIL for
 * sigma <= sigma_N (bisection, 64 halvings from [0, 1]: wrench.py tilt_reach) */
static void tilt_reach(const double *c, double *reach) {
    int N, it;
    for (N = 0; N <= TILT_DEGREE; N++) {
        double lo = 0.0, hi = 1.0;
        for (it = 0; it < 64; it++) {
            double mid = 0.5 * (lo + hi);
            if (tilt_tail(c, mid, N) <= TILT_TAIL) lo = mid;
            else hi = mid;
        }
        reach[N] = lo;
    }
}

/* the first degree N <= TILT_DEGREE with sigma <= sigma_N; -1 if none (re-centre) */
static int tilt_degree(const double *reach, double sigma) {
    int n;
    for (n = 0; n <= TILT_DEGREE; n++)
        if (sigma <= reach[n]) return n;
    return -1;
}

/* lambda_k(x) = int_{-1}^{1} t^k e^{x t} dt, k <= n: the series for |x| < SERIES, else the
 * upward recurrence (wrench.py _lambdas) */
static void lambdas(cplx x, int n, cplx *lam) {
    int k, j;
    if (c_abs(x) < SERIES) {
        cplx p[LAMBDA_TERMS + 1];
        p[0] = c_make(1.0, 0.0);
        for (j = 1; j <= LAMBDA_TERMS; j++) p[j] = c_scale(INV[j], c_mul(p[j - 1], x));
        for (k = 0; k <= n; k++) {
            cplx acc = c_make(0, 0);
            for (j = k % 2; j <= LAMBDA_TERMS; j += 2)
                acc = c_add(acc, c_scale(2.0 / (k + j + 1), p[j]));
            lam[k] = acc;
        }
        return;
    }
    {
        cplx ep = c_exp(x), em = c_exp(c_make(-x.re, -x.im));
        cplx odd = c_add(ep, em), even = c_sub(ep, em);
        lam[0] = c_div(even, x);
        for (k = 1; k <= n; k++)
            lam[k] = c_div(c_sub(k % 2 ? odd : even, c_scale((double)k, lam[k - 1])), x);
    }
}

/* t[k] = (1/k!) int_{c-h}^{c+h} s^k e^{u s} ds, k <= n */
static void axis_moments(cplx u, double c, double h, int n, cplx *t) {
    cplx E[TILT_DEGREE + 2], lam[TILT_DEGREE + 2], ell[TILT_DEGREE + 2];
    double f = h;
    int j, k, m;
    E[0] = c_exp(c_scale(c, u));
    for (j = 1; j <= n; j++) E[j] = c_scale(c * INV[j], E[j - 1]);
    lambdas(c_scale(h, u), n, lam);
    for (k = 0; k <= n; k++) {
        if (k) f = f * h * INV[k];
        ell[k] = c_scale(f, lam[k]);
    }
    for (m = 0; m <= n; m++) {
        cplx acc = c_make(0, 0);
        for (k = 0; k <= m; k++) acc = c_add(acc, c_mul(E[m - k], ell[k]));
        t[m] = acc;
    }
}

/* a turn's node across the bundle: weight e^{u c} c^k / k! */
static void node_moments(cplx u, double c, double weight, int n, cplx *t) {
    cplx E = c_exp(c_scale(c, u));
    int j;
    t[0] = c_scale(weight, E);
    for (j = 1; j <= n; j++) {
        E = c_scale(c * INV[j], E);
        t[j] = c_scale(weight, E);
    }
}

/* acc += m p for TILT_SUMS entries (c_add(acc, c_mul(m, p)) each; SoA: vector code) */
static void cmul_add(double *restrict accr, double *restrict acci, const double *restrict mr,
                     const double *restrict mi, cplx p) {
    int k;
    for (k = 0; k < TILT_SUMS; k++) {
        double re = mr[k] * p.re - mi[k] * p.im, im = mr[k] * p.im + mi[k] * p.re;
        accr[k] = accr[k] + re;
        acci[k] = acci[k] + im;
    }
}

/* the mover-frame Gamma of wave m as TPS in the deviations from att: out[72][n] */
static void tilt_wave(WrenchModel *wm, int m, double R0[3][3],
                      double Rt[3][3][TILT_MONO], cplx (*out)[TILT_MONO]) {
    const Geometry *geo = &wm->geo;
    const Tps *tp = &wm->tilt_tp;
    TiltScratch *sc = &wm->tilt_scratch;
    const Tps *tu = &sc->tu;
    const cplx *w = geo->w[m];
    int n = tp->n, N1 = TILT_DEGREE + 1, a, i, g, b, j, seg, c, k;
    cplx u0[3];
    double sf = geo->scale * (geo->b[m][2].re / w[2].re);
    for (a = 0; a < 3; a++) {                     /* u = u0 + (R - R0)^T w */
        u0[a] = c_make(0, 0);
        for (i = 0; i < 3; i++) u0[a] = c_add(u0[a], c_scale(R0[i][a], w[i]));
        for (g = 1; g < n; g++) {
            cplx s = c_make(0, 0);
            for (i = 0; i < 3; i++) s = c_add(s, c_scale(Rt[i][a][g], w[i]));
            sc->u[a][g] = sc->du[a][g] = s;
        }
        sc->u[a][0] = u0[a];
        sc->du[a][0] = c_make(0, 0);
    }
    for (g = 0; g < n; g++) sc->P[0][g] = c_make(g == 0, 0);      /* du^{e_b}, |e_b| <= D */
    for (b = 1; b < tu->upto[TILT_DEGREE]; b++)
        tps_mul(tp, sc->P[tu->parent[b]], sc->du[tu->var[b]], sc->P[b]);
    /* the coils' moments M[b][coil][i] = sum_seg d_i prod_a t_a[e_b[a]] */
    for (a = 0; a < 3; a++) sc->t_ch[a][0] = sc->t_ch[a][1] = -1.0;   /* no half is < 0 */
    /* every segment spans the coil's height (one z box): M_b = S01 t_2[e_2] with
     * S01 = sum_seg d_i t_0[e_0] t_1[e_1]; a box axis' moments are the last segment's when
     * its centre and half are; a zero d_i adds nothing (S + (+-0) = S): wrench.py's values */
    axis_moments(u0[2], geo->centre[0][2], geo->half[0][2], N1, sc->t[2]);
    for (c = 0; c < N_COILS; c++)
        for (i = 0; i < 2; i++)
            for (a = 0; a <= N1; a++)
                for (b = 0; a + b <= N1; b++) sc->S01[c][i][a][b] = c_make(0, 0);
    for (seg = 0; seg < geo->n_seg; seg++) {
        const double *d = geo->direction[seg];
        c = seg / geo->per_coil;
        for (a = 0; a < 2; a++) {
            if (geo->turns && a == geo->radial[seg]) {
                node_moments(u0[a], geo->centre[seg][a], geo->weight[seg], N1, sc->t[a]);
                sc->t_ch[a][1] = -1.0;
            } else if (sc->t_ch[a][0] != geo->centre[seg][a]
                       || sc->t_ch[a][1] != geo->half[seg][a]) {
                axis_moments(u0[a], geo->centre[seg][a], geo->half[seg][a], N1, sc->t[a]);
                sc->t_ch[a][0] = geo->centre[seg][a];
                sc->t_ch[a][1] = geo->half[seg][a];
            }
        }
        for (a = 0; a <= N1; a++)
            for (b = 0; a + b <= N1; b++) {
                cplx p01 = c_mul(sc->t[0][a], sc->t[1][b]);
                for (i = 0; i < 2; i++)
                    if (d[i] != 0.0)
                        sc->S01[c][i][a][b] = c_add(sc->S01[c][i][a][b], c_scale(d[i], p01));
            }
    }
    for (b = 0; b < tu->n; b++) {
        const int *e = tu->exps[b];
        for (c = 0; c < N_COILS; c++)
            for (i = 0; i < 2; i++) sc->M[b][c][i] = c_mul(sc->S01[c][i][e[0]][e[1]], sc->t[2][e[2]]);
    }
    /* V_i = sum_b M_b du^b; T_ij = dV_i/du_j = sum_b (b_j + 1) M_{b + e_j} du^b: the 96
     * sums (coil, i; V, T_i0, T_i1, T_i2) of a coefficient g side by side, over b in order */
    for (b = 0; b < tu->upto[TILT_DEGREE]; b++)
        for (c = 0; c < N_COILS; c++)
            for (i = 0; i < 2; i++) {
                int k0 = (c * 2 + i) * 4;
                sc->MMr[b][k0] = sc->M[b][c][i].re;
                sc->MMi[b][k0] = sc->M[b][c][i].im;
                for (j = 0; j < 3; j++) {
                    cplx mm = c_scale((double)(tu->exps[b][j] + 1), sc->M[tu->plus[b][j]][c][i]);
                    sc->MMr[b][k0 + 1 + j] = mm.re;
                    sc->MMi[b][k0 + 1 + j] = mm.im;
                }
            }
    for (g = 0; g < n; g++) {
        double accr[TILT_SUMS], acci[TILT_SUMS];
        for (k = 0; k < TILT_SUMS; k++) accr[k] = acci[k] = 0.0;
        for (b = 0; b < tu->upto[tp->deg[g]]; b++)
            cmul_add(accr, acci, sc->MMr[b], sc->MMi[b], sc->P[b][g]);
        for (c = 0; c < N_COILS; c++)
            for (i = 0; i < 2; i++) {
                int k0 = (c * 2 + i) * 4;
                sc->V[c][i][g] = c_make(accr[k0], acci[k0]);
                for (j = 0; j < 3; j++)
                    sc->T[c][i][j][g] = c_make(accr[k0 + 1 + j], acci[k0 + 1 + j]);
            }
    }
    for (c = 0; c < N_COILS; c++) {
        cplx *Vx = sc->V[c][0], *Vy = sc->V[c][1], tr[TILT_MONO], p1[TILT_MONO],
             p2[TILT_MONO], Tu[2][TILT_MONO];
        for (g = 0; g < n; g++) tr[g] = c_add(sc->T[c][0][0][g], sc->T[c][1][1][g]);
        for (i = 0; i < 2; i++) {
            tps_mul(tp, sc->T[c][i][0], sc->u[0], Tu[i]);
            tps_mul(tp, sc->T[c][i][1], sc->u[1], p1);
            for (g = 0; g < n; g++) Tu[i][g] = c_add(Tu[i][g], p1[g]);
            tps_mul(tp, sc->T[c][i][2], sc->u[2], p1);
            for (g = 0; g < n; g++) Tu[i][g] = c_add(Tu[i][g], p1[g]);
        }
        tps_mul(tp, Vy, sc->u[2], p1);
        for (g = 0; g < n; g++) out[0 * N_COILS + c][g] = c_scale(sf, p1[g]);
        tps_mul(tp, Vx, sc->u[2], p1);
        for (g = 0; g < n; g++) out[1 * N_COILS + c][g] = c_scale(-sf, p1[g]);
        tps_mul(tp, Vx, sc->u[1], p1);
        tps_mul(tp, Vy, sc->u[0], p2);
        for (g = 0; g < n; g++) out[2 * N_COILS + c][g] = c_scale(sf, c_sub(p1[g], p2[g]));
        for (k = 0; k < 2; k++) {
            tps_mul(tp, sc->u[k], tr, p1);
            for (g = 0; g < n; g++)
                out[(3 + k) * N_COILS + c][g] = c_scale(sf, c_sub(Tu[k][g], p1[g]));
        }
        tps_mul(tp, sc->u[2], tr, p1);
        for (g = 0; g < n; g++) out[5 * N_COILS + c][g] = c_scale(-sf, p1[g]);
    }
}

/* the reference at q's attitude and plane: A_tilt[group] = Re sum_{m in group}
 * e^{i (a k x + b k y)} Gamma_m (TPS) */
static void tilt_build(WrenchModel *wm, const double q[6]) {
    const Geometry *geo = &wm->geo;
    TiltScratch *sc = &wm->tilt_scratch;
    double R0[3][3];
    cplx X[MAX_HARM], Y[MAX_HARM];
    int m, g, a, j, v, n, all[3] = {1, 1, 1};
    tps_tables(&wm->tilt_tp, wm->tilt_free, TILT_DEGREE, 1);
    tps_tables(&sc->tu, all, TILT_DEGREE + 1, 0);
    n = wm->tilt_tp.n;
    rotation(q[3], q[4], q[5], R0);
    rotation_tps(&wm->tilt_tp, q + 3, sc->Rt);
    for (a = 0; a < 3; a++)
        for (j = 0; j < 3; j++) sc->Rt[a][j][0] = 0.0;          /* R - R0 */
    axis_table(geo->k, q[0], geo->n_harm, X);
    axis_table(geo->k, q[1], geo->n_harm, Y);
    for (g = 0; g < geo->n_groups; g++)
        for (a = 0; a < n; a++)
            for (j = 0; j < 6 * N_COILS; j++) wm->A_tilt[g][a][j] = 0.0;
    for (m = 0; m < geo->n_waves; m++) {
        cplx e = plane_phase(geo, X, Y, m);
        tilt_wave(wm, m, R0, sc->Rt, sc->G);
        for (a = 0; a < n; a++) {
            double *A = wm->A_tilt[geo->group[m]][a];
            for (j = 0; j < 6 * N_COILS; j++)
                A[j] += e.re * sc->G[j][a].re - e.im * sc->G[j][a].im;
        }
    }
    for (v = 0; v < 3; v++) {
        wm->tilt_att[v] = q[3 + v];
        wm->tilt_ref_free[v] = wm->tilt_free[v];
    }
    wm->tilt_xy[0] = q[0];
    wm->tilt_xy[1] = q[1];
    wm->tilt = 1;
    wm->tilt_has_z = 0;
    wm->tilt_builds++;
}

/* Halbach, per decay group: sum |b_z|, the majorant's coefficients at W_g = |w|max,g
 * |s|max, L_g = int e^{-kappa_g s_z} over the coils' height (wrench.py _tilt_groups) */
static void tilt_groups(WrenchModel *wm) {
    const Geometry *geo = &wm->geo;
    double wmax[MAX_WAVES], c = geo->centre[0][2], h = geo->half[0][2];
    int m, g, a;
    for (g = 0; g < geo->n_groups; g++) wm->tilt_amp[g] = wmax[g] = 0.0;
    for (m = 0; m < geo->n_waves; m++) {
        double ww = 0.0;
        g = geo->group[m];
        wm->tilt_amp[g] += fabs(geo->b[m][2].re);
        for (a = 0; a < 3; a++) ww += c_abs(geo->w[m][a]) * c_abs(geo->w[m][a]);
        if (sqrt(ww) > wmax[g]) wmax[g] = sqrt(ww);
    }
    for (g = 0; g < geo->n_groups; g++) {
        double kap = geo->kappa[g];
        tilt_majorant(wmax[g] * geo->s_max, wm->tilt_cg[g]);
        wm->tilt_L[g] = (exp(-kap * (c - h)) - exp(-kap * (c + h))) / kap;
    }
}

/* the majorant weighted over the groups at z, the reference tilted by tau:
 * sum_g w+_g c_n(W_g) / sum_g w-_g times TILT_Z_MARGIN (wrench.py tilt_weighted) */
static void tilt_weighted(WrenchModel *wm, double z, double tau) {
    const Geometry *geo = &wm->geo;
    double num[TILT_TERMS], den = 0.0;
    int g, n;
    for (n = 0; n < TILT_TERMS; n++) num[n] = 0.0;
    for (g = 0; g < geo->n_groups; g++) {
        double kap = geo->kappa[g];
        double hi = wm->tilt_amp[g] * wm->tilt_L[g] * exp(-kap * (z - tau * geo->s_max));
        den += wm->tilt_amp[g] * wm->tilt_L[g] * exp(-kap * (z + tau * geo->s_max));
        for (n = 0; n < TILT_TERMS; n++) num[n] += hi * wm->tilt_cg[g][n];
    }
    for (n = 0; n < TILT_TERMS; n++) num[n] = TILT_Z_MARGIN * (num[n] / den);
    tilt_reach(num, wm->tilt_C);
}

/* B_tilt[r] = sum_g e^{-kappa_g z} (-kappa_g)^r A_tilt[g], r <= MOMENTS, z_ref = z; the
 * weighted majorant there */
static void tilt_moments(WrenchModel *wm, double z) {
    const Geometry *geo = &wm->geo;
    double c[MAX_WAVES], R0[3][3];
    int g, r, a, j, n = wm->tilt_tp.n;
    rotation(wm->tilt_att[0], wm->tilt_att[1], wm->tilt_att[2], R0);
    tilt_weighted(wm, z, fabs(R0[2][0]) + fabs(R0[2][1]));
    for (g = 0; g < geo->n_groups; g++) c[g] = exp(-geo->kappa[g] * z);
    for (r = 0; r <= MOMENTS; r++) {
        for (a = 0; a < n; a++) {
            for (j = 0; j < 6 * N_COILS; j++) wm->B_tilt[r][a][j] = 0.0;
            for (g = 0; g < geo->n_groups; g++)
                axpy8(wm->B_tilt[r][a], wm->A_tilt[g][a], c[g], 6 * N_COILS);
        }
        for (g = 0; g < geo->n_groups; g++) c[g] = c[g] * -geo->kappa[g];
    }
    wm->tilt_z = z;
    wm->tilt_has_z = 1;
}

static int tilt_usable(const WrenchModel *wm) {
    return wm->xy_held && (wm->tilt_free[0] || wm->tilt_free[1] || wm->tilt_free[2])
           && wm->geo.n_groups <= TILT_GROUPS;
}

/* the reference (built or moved as needed) and the monomials of q's deviations to the
 * evaluation's degree: their number */
static int tilt_prepare(WrenchModel *wm, const double q[6], double *mono) {
    const Geometry *geo = &wm->geo;
    double d[3], sigma = 0.0;
    int v, N, g, n, halbach = geo->n_waves != 2;
    int stale = !wm->tilt || q[0] != wm->tilt_xy[0] || q[1] != wm->tilt_xy[1];
    const Tps *tp = &wm->tilt_tp;
    for (v = 0; v < 3; v++)
        stale = stale || wm->tilt_ref_free[v] != wm->tilt_free[v]
                || (!wm->tilt_free[v] && q[3 + v] != wm->tilt_att[v]);
    if (stale) tilt_build(wm, q);
    if (halbach && (!wm->tilt_has_z || !(geo->kappa_max * fabs(q[2] - wm->tilt_z)
                                          <= DECAY_SERIES)))
        tilt_moments(wm, q[2]);
    for (v = 0; v < 3; v++) d[v] = q[3 + v] - wm->tilt_att[v];
    for (v = 0; v < 3; v++)
        if (wm->tilt_free[v]) sigma += fabs(d[v]);
    N = tilt_degree(halbach ? wm->tilt_C : wm->tilt_c, sigma);
    if (N < 0) {                                  /* beyond the series: re-centre */
        tilt_build(wm, q);
        if (halbach) tilt_moments(wm, q[2]);
        d[0] = d[1] = d[2] = 0.0;
        N = 0;
    }
    wm->tilt_degree = N;
    n = tp->upto[N];
    mono[0] = 1.0;
    for (g = 1; g < n; g++) mono[g] = mono[tp->parent[g]] * d[tp->var[g]];
    return n;
}

/* world = blockdiag(R, R) times the mover frame's m (w columns) */
static void tilt_world(const double q[6], const double *m, int w, double *out) {
    double R[3][3];
    int blk, i, c, j;
    rotation(q[3], q[4], q[5], R);
    for (blk = 0; blk < 6; blk += 3)
        for (i = 0; i < 3; i++)
            for (c = 0; c < w; c++) {
                double s = 0.0;
                for (j = 0; j < 3; j++) s += R[i][j] * m[(blk + j) * w + c];
                out[(blk + i) * w + c] = s;
            }
}

void wrench_model_tilt_wrench(WrenchModel *wm, const double q[6], const double i[N_COILS],
                              double out[6]) {
    double mono[TILT_MONO], m[6], ez;
    int n = tilt_prepare(wm, q, mono), a, k, c, same = wm->tilt_Di_builds == wm->tilt_builds;
    for (c = 0; c < N_COILS; c++) same = same && wm->tilt_Di_i[c] == i[c];
    if (!same) {                                  /* contract anew: this reference, these i */
        wm->tilt_Di_builds = wm->tilt_builds;
        wm->tilt_Di_n = 0;
        for (c = 0; c < N_COILS; c++) wm->tilt_Di_i[c] = i[c];
    }
    for (a = wm->tilt_Di_n; a < n; a++)           /* D_a = A_a i, the monomials in use */
        for (k = 0; k < 6; k++) {
            double s = 0.0;
            for (c = 0; c < N_COILS; c++) s += wm->A_tilt[0][a][k * N_COILS + c] * i[c];
            wm->tilt_Di[a][k] = s;
        }
    if (n > wm->tilt_Di_n) wm->tilt_Di_n = n;
    ez = exp(-wm->geo.k * q[2]);
    for (k = 0; k < 6; k++) {
        double s = 0.0;
        for (a = 0; a < n; a++) s += mono[a] * wm->tilt_Di[a][k];
        m[k] = ez * s;
    }
    tilt_world(q, m, 1, out);
}

int wrench_model_tilt_held(const WrenchModel *wm) {
    return tilt_usable(wm) && wm->geo.n_waves == 2;
}

static void tilt_matrix(WrenchModel *wm, const double q[6], double *gamma) {
    const Geometry *geo = &wm->geo;
    double mono[TILT_MONO], G[6 * N_COILS];
    int g, j;
    {
        int n = tilt_prepare(wm, q, mono);
        if (geo->n_waves == 2) {                  /* one decay group: exp(-k z) itself */
            double ez = exp(-geo->k * q[2]);
            for (j = 0; j < 6 * N_COILS; j++) G[j] = 0.0;
            for (g = 0; g < n; g++) axpy8(G, wm->A_tilt[0][g], mono[g], 6 * N_COILS);
            for (j = 0; j < 6 * N_COILS; j++) G[j] = ez * G[j];
        } else {
            double dz, C[6 * N_COILS];
            int r, nz;
            dz = q[2] - wm->tilt_z;
            nz = dz == 0.0 ? 0 : series_degree(geo->kappa_max * fabs(dz));
            if (nz > MOMENTS) nz = MOMENTS;
            for (r = nz; r >= 0; r--) {
                double f = r < nz ? dz * INV[r + 1] : 0.0;
                for (j = 0; j < 6 * N_COILS; j++) C[j] = 0.0;
                for (g = 0; g < n; g++) axpy8(C, wm->B_tilt[r][g], mono[g], 6 * N_COILS);
                if (r == nz)
                    for (j = 0; j < 6 * N_COILS; j++) G[j] = C[j];
                else
                    for (j = 0; j < 6 * N_COILS; j++) G[j] = C[j] + f * G[j];
            }
        }
    }
    tilt_world(q, G, N_COILS, gamma);             /* world axes: blockdiag(R, R) */
}

void wrench_model_matrix(WrenchModel *wm, const double q[6], double gamma[6][N_COILS]) {
    double k = wm->geo.k, ez, kx, ky, ph[4];
    int j, r;
    if (tilt_usable(wm)) {
        tilt_matrix(wm, q, &gamma[0][0]);
        return;
    }
    wrench_model_basis(wm, q + 3);
    ez = exp(-k * q[2]);
    kx = k * q[0];
    ky = k * q[1];
    if (wm->geo.n_waves != 2) {
        matrix_halbach(wm, q, &gamma[0][0]);
        return;
    }
    ph[0] = ez * cos(kx); ph[1] = ez * sin(kx); ph[2] = ez * cos(ky); ph[3] = ez * sin(ky);
    for (j = 0; j < 6 * N_COILS; j++) {
        double s = 0.0;
        for (r = 0; r < 4; r++) s += ph[r] * wm->Gr[r][j];
        gamma[j / N_COILS][j % N_COILS] = s;
    }
}

void wrench_phases(const Geometry *geo, const double p[3], cplx *e) {
    int m;
    for (m = 0; m < geo->n_waves; m++) {
        const cplx *w = geo->w[m];       /* w = (i a k, i b k, -k_ab): re and im apart */
        e[m] = c_exp(c_make(w[0].re * p[0] + w[1].re * p[1] + w[2].re * p[2],
                            w[0].im * p[0] + w[1].im * p[1] + w[2].im * p[2]));
    }
}

void wrench_held(const Geometry *geo, const cplx *Gi, const double p[3], int n,
                 double *out) {
    cplx e[MAX_WAVES];
    int m, k;
    wrench_phases(geo, p, e);
    for (k = 0; k < n; k++) {
        double s = 0.0;
        for (m = 0; m < geo->n_waves; m++) s += e[m].re * Gi[6 * m + k].re - e[m].im * Gi[6 * m + k].im;
        out[k] = s;
    }
}
