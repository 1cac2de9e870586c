#include "electrics.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "message.h"
#include "params.h"

/* Kp = 2 pi f L_hat, Ki = 2 pi f R_hat */
static void loop_gains(double L_hat, double R_hat, double bandwidth, double *Kp, double *Ki) {
    double w = 2 * PI * bandwidth;
    *Kp = w * L_hat;
    *Ki = w * R_hat;
}

int check_loop_options(double L, double M_adjacent, double M_outer, const LoopOptions *o,
                       char *msg) {
    const char *pos_names[] = {"L_coil", "loop_rate", "loop_bandwidth", "U_max",
                               "noise_bandwidth"};
    const double pos[] = {L, o->loop_rate, o->bandwidth, o->U_max, o->noise_bandwidth};
    const char *nn_names[] = {"gain_err", "offset_err", "noise_rms"};
    const double nn[] = {o->gain_err, o->offset_err, o->noise_rms};
    char r1[32], r2[32], r3[32];
    int j;
    for (j = 0; j < 5; j++)
        if (!(isfinite(pos[j]) && pos[j] > 0)) {
            snprintf(msg, MESSAGE_MAX, "parameter %s = %s must be a finite number > 0 "
                     "(amplifier = current_loop)", pos_names[j], repr_double(pos[j], r1));
            return 1;
        }
    if (check_finite("M_adjacent", M_adjacent, msg) || check_finite("M_outer", M_outer, msg))
        return 1;
    if (!(L * L - M_adjacent * M_adjacent > 0
          && (L - M_outer) * (L * (L + M_outer) - 2 * M_adjacent * M_adjacent) > 0)) {
        snprintf(msg, MESSAGE_MAX, "parameter M_adjacent = %s and M_outer = %s must make the "
                 "unit's inductance matrix positive definite (L_coil = %s)",
                 repr_double(M_adjacent, r1), repr_double(M_outer, r2), repr_double(L, r3));
        return 1;
    }
    for (j = 0; j < 3; j++)
        if (check_non_negative(nn_names[j], nn[j], msg)) return 1;
    if (!(o->bandwidth < o->loop_rate / 2)) {
        snprintf(msg, MESSAGE_MAX, "parameter loop_bandwidth = %s must be below half the "
                 "loop_rate = %s", repr_double(o->bandwidth, r1), repr_double(o->loop_rate, r2));
        return 1;
    }
    return 0;
}

int current_loop_init(CurrentLoop *cl, double L, double R20, double M_adjacent,
                      double M_outer, const LoopOptions *o, int64_t seed, char *msg) {
    ErrorStream s;
    double w[N_COILS];
    int j;
    if (check_loop_options(L, M_adjacent, M_outer, o, msg)) return 1;
    memset(cl, 0, sizeof *cl);
    cl->L = L; cl->M_adjacent = M_adjacent; cl->M_outer = M_outer;
    cl->loop_rate = o->loop_rate; cl->U_max = o->U_max;
    loop_gains(L, R20, o->bandwidth, &cl->Kp, &cl->Ki);
    if (error_stream_init(&s, o->gain_err, "gaussian", seed, N_COILS, STREAM_AMP_GAIN, msg))
        return 1;
    error_stream_draw(&s, cl->gain);
    if (error_stream_init(&s, o->offset_err, "gaussian", seed, N_COILS, STREAM_AMP_OFFSET,
                          msg))
        return 1;
    error_stream_draw(&s, cl->offset);
    cl->noise_rms = o->noise_rms; cl->noise_bw = o->noise_bandwidth;
    if (error_stream_init(&cl->white, o->noise_rms > 0 ? 1.0 : 0.0, "gaussian", seed, N_COILS,
                          STREAM_AMP_NOISE, msg))
        return 1;
    error_stream_draw(&cl->white, w);
    for (j = 0; j < N_COILS; j++) cl->noise[j] = cl->noise_rms * w[j];
    return 0;
}

int current_loop_substeps(const CurrentLoop *cl, double h) {
    double n = nearbyint(h * cl->loop_rate);     /* Python's round(): half to even */
    return n < 1 ? 1 : (int)n;
}

static double lm(const CurrentLoop *cl, int k, int m) {
    int d = k > m ? k - m : m - k;
    return d == 0 ? cl->L : d == 1 ? cl->M_adjacent : cl->M_outer;
}

static void prepare_full(CurrentLoop *cl, double dt, const double R[N_COILS]) {
    double A[N_COILS][N_COILS];
    int k, m;
    for (k = 0; k < N_COILS; k++)
        for (m = 0; m < N_COILS; m++) {
            double l = cl->Lfull[k][m] / dt;
            double r = k == m ? R[k] / 2 : 0.0;
            A[k][m] = l + r;
            cl->Bf[k][m] = l - r;
        }
    invert(N_COILS, (const double (*)[N_COILS])A, cl->Afinv);
    cl->dt = dt;
    memcpy(cl->R, R, sizeof cl->R);
    cl->prepared = 1;
}

static void coil_step_full(CurrentLoop *cl, const double u[N_COILS], const double emf[N_COILS],
                           double dt, const double R[N_COILS], double i_m[N_COILS]) {
    double rhs[N_COILS], nw[N_COILS];
    int j, m;
    if (!cl->prepared || cl->dt != dt || memcmp(cl->R, R, sizeof cl->R) != 0)
        prepare_full(cl, dt, R);
    for (j = 0; j < N_COILS; j++) {
        double s = 0.0;
        for (m = 0; m < N_COILS; m++) s += cl->Bf[j][m] * cl->i[m];
        rhs[j] = s + u[j] - emf[j];
    }
    for (j = 0; j < N_COILS; j++) {
        double s = 0.0;
        for (m = 0; m < N_COILS; m++) s += cl->Afinv[j][m] * rhs[m];
        nw[j] = s;
    }
    for (j = 0; j < N_COILS; j++) {
        i_m[j] = 0.5 * (cl->i[j] + nw[j]);
        cl->i[j] = nw[j];
        cl->u[j] = u[j];
    }
}

static void prepare(CurrentLoop *cl, double dt, const double R[N_COILS]) {
    int u, k, m;
    for (u = 0; u < 4; u++) {
        double a[3][3], c[3][3], det;
        for (k = 0; k < 3; k++)
            for (m = 0; m < 3; m++) {
                double l = lm(cl, k, m) / dt;
                double r = k == m ? R[3 * u + k] / 2 : 0.0;
                a[k][m] = l + r;
                cl->B[3 * u + k][m] = l - r;
            }
        c[0][0] = a[1][1] * a[2][2] - a[1][2] * a[2][1];
        c[0][1] = a[1][2] * a[2][0] - a[1][0] * a[2][2];
        c[0][2] = a[1][0] * a[2][1] - a[1][1] * a[2][0];
        c[1][0] = a[0][2] * a[2][1] - a[0][1] * a[2][2];
        c[1][1] = a[0][0] * a[2][2] - a[0][2] * a[2][0];
        c[1][2] = a[0][1] * a[2][0] - a[0][0] * a[2][1];
        c[2][0] = a[0][1] * a[1][2] - a[0][2] * a[1][1];
        c[2][1] = a[0][2] * a[1][0] - a[0][0] * a[1][2];
        c[2][2] = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        det = a[0][0] * c[0][0] + a[0][1] * c[0][1] + a[0][2] * c[0][2];
        for (k = 0; k < 3; k++)
            for (m = 0; m < 3; m++) cl->Ainv[3 * u + k][m] = c[m][k] / det;
    }
    cl->dt = dt;
    memcpy(cl->R, R, sizeof cl->R);
    cl->prepared = 1;
}

void current_loop_control(CurrentLoop *cl, const double i_cmd[N_COILS], double dt,
                          double u[N_COILS]) {
    int j;
    for (j = 0; j < N_COILS; j++) {
        double sensed = (1.0 + cl->gain[j]) * cl->i[j] + cl->offset[j] + cl->noise[j];
        double err = i_cmd[j] - sensed;
        double v = cl->Kp * err + cl->x[j];
        int grow = !((v > cl->U_max && err > 0) || (v < -cl->U_max && err < 0));
        u[j] = v < -cl->U_max ? -cl->U_max : v > cl->U_max ? cl->U_max : v;
        if (grow) cl->x[j] = cl->x[j] + cl->Ki * dt * err;
    }
    if (cl->noise_rms > 0) {
        double w[N_COILS];
        if (!cl->noise_prepared || cl->noise_dt != dt) {
            cl->a = exp(-2 * PI * cl->noise_bw * dt);
            cl->b = cl->noise_rms * sqrt(-expm1(-4 * PI * cl->noise_bw * dt));
            cl->noise_dt = dt;
            cl->noise_prepared = 1;
        }
        error_stream_draw(&cl->white, w);
        for (j = 0; j < N_COILS; j++) cl->noise[j] = cl->a * cl->noise[j] + cl->b * w[j];
    }
}

void current_loop_coil_step(CurrentLoop *cl, const double u[N_COILS],
                            const double emf[N_COILS], double dt, const double R[N_COILS],
                            double i_m[N_COILS]) {
    double rhs[N_COILS], nw[N_COILS];
    int un, k;
    if (cl->full) {
        coil_step_full(cl, u, emf, dt, R, i_m);
        return;
    }
    if (!cl->prepared || cl->dt != dt || memcmp(cl->R, R, sizeof cl->R) != 0)
        prepare(cl, dt, R);
    for (un = 0; un < 4; un++)
        for (k = 0; k < 3; k++) {
            int j = 3 * un + k;
            rhs[j] = cl->B[j][0] * cl->i[3 * un] + cl->B[j][1] * cl->i[3 * un + 1]
                     + cl->B[j][2] * cl->i[3 * un + 2] + u[j] - emf[j];
        }
    for (un = 0; un < 4; un++)
        for (k = 0; k < 3; k++) {
            int j = 3 * un + k;
            nw[j] = cl->Ainv[j][0] * rhs[3 * un] + cl->Ainv[j][1] * rhs[3 * un + 1]
                    + cl->Ainv[j][2] * rhs[3 * un + 2];
        }
    for (k = 0; k < N_COILS; k++) {
        i_m[k] = 0.5 * (cl->i[k] + nw[k]);
        cl->i[k] = nw[k];
        cl->u[k] = u[k];
    }
}

/* --- coupling between units (option M_units): the loops of electrics.unit_coupling --------- */
static double G0(double u, double d) {
    if (d == 0.0) {            /* collinear filaments of two units: the finite limit */
        double a = fabs(u);
        return a * log(2.0 * a) - a;
    }
    return u * asinh(u / d) - sqrt(u * u + d * d);
}

static double parallel(double a1, double a2, double b1, double b2, double d) {
    return G0(a2 - b1, d) - G0(a1 - b1, d) - G0(a2 - b2, d) + G0(a1 - b2, d);
}

typedef struct { double cx, cy, hx, hy, z; } FilamentLoop;

#define MAX_LOOPS (COUPLING_NR * COUPLING_NZ)

static void coil_loops(const MotorParams *p, int coil, int nr, int nz, FilamentLoop *out) {
    double c = p->c_bundle, h = p->h_coil, s = p->side_spacing, L = p->L_side;
    double pitch = 4 * p->tau / 3;
    double ux[4], uy[4];
    int u = coil / 3, j = coil % 3 + 1, along_y = u == 0 || u == 2, r, k, n = 0;
    double off = (j - 2) * pitch, cx, cy;
    ux[0] = 0.0; uy[0] = p->Y0; ux[1] = p->X0; uy[1] = 0.0;       /* A, B, C, D */
    ux[2] = 0.0; uy[2] = -p->Y0; ux[3] = -p->X0; uy[3] = 0.0;
    cx = along_y ? ux[u] + off : ux[u];
    cy = along_y ? uy[u] : uy[u] + off;
    for (r = 0; r < nr; r++) {
        double d = -c / 2 + (r + 0.5) * c / nr, a = s / 2 + d, b = L / 2 + d;
        for (k = 0; k < nz; k++) {
            out[n].cx = cx; out[n].cy = cy;
            out[n].hx = along_y ? a : b; out[n].hy = along_y ? b : a;
            out[n].z = (k + 0.5) * h / nz;
            n++;
        }
    }
}

static double loops_pair_sum(const FilamentLoop *P, const FilamentLoop *Q, int n) {
    const double sg[2] = {1.0, -1.0};
    double total = 0.0;
    int a, b, i1, i2;
    for (a = 0; a < n; a++)
        for (b = 0; b < n; b++) {
            const FilamentLoop *p = &P[a], *q = &Q[b];
            double dz = p->z - q->z;
            for (i1 = 0; i1 < 2; i1++)
                for (i2 = 0; i2 < 2; i2++) {
                    double s1 = sg[i1], s2 = sg[i2];
                    double dx = (p->cx + s1 * p->hx) - (q->cx + s2 * q->hx), dy;
                    total += s1 * s2 * parallel(p->cy - p->hy, p->cy + p->hy, q->cy - q->hy,
                                                q->cy + q->hy, sqrt(dx * dx + dz * dz));
                    dy = (p->cy + s1 * p->hy) - (q->cy + s2 * q->hy);
                    total += s1 * s2 * parallel(p->cx - p->hx, p->cx + p->hx, q->cx - q->hx,
                                                q->cx + q->hx, sqrt(dy * dy + dz * dz));
                }
        }
    return total;
}

void unit_coupling(const MotorParams *p, int nr, int nz, double M[N_COILS][N_COILS]) {
    FilamentLoop loops[N_COILS][MAX_LOOPS];
    double ratio = (double)p->n_turns / (nr * nz);
    double scale = MU0 / (4 * PI) * (ratio * ratio);
    int j, k;
    for (j = 0; j < N_COILS; j++) coil_loops(p, j, nr, nz, loops[j]);
    for (j = 0; j < N_COILS; j++) M[j][j] = 0.0;
    for (j = 0; j < N_COILS; j++)
        for (k = j + 1; k < N_COILS; k++)
            M[j][k] = M[k][j] = j / 3 != k / 3 ? scale * loops_pair_sum(loops[j], loops[k],
                                                                        nr * nz) : 0.0;
}

void inductance_matrix(double L, double M_adjacent, double M_outer,
                       const double coupling[N_COILS][N_COILS], double out[N_COILS][N_COILS]) {
    int j, k;
    for (j = 0; j < N_COILS; j++)
        for (k = 0; k < N_COILS; k++) {
            double v = 0.0;
            if (j / 3 == k / 3) {
                int d = j > k ? j - k : k - j;
                v = d == 0 ? L : d == 1 ? M_adjacent : M_outer;
            }
            out[j][k] = coupling ? v + coupling[j][k] : v;
        }
}

static int positive_definite(int n, const double A[N_COILS][N_COILS]) {
    double low[N_COILS][N_COILS];
    int i, j, k;
    for (j = 0; j < n; j++) {
        double s = A[j][j];
        for (k = 0; k < j; k++) s -= low[j][k] * low[j][k];
        if (!(s > 0)) return 0;
        low[j][j] = sqrt(s);
        for (i = j + 1; i < n; i++) {
            double t = A[i][j];
            for (k = 0; k < j; k++) t -= low[i][k] * low[j][k];
            low[i][j] = t / low[j][j];
        }
    }
    return 1;
}

void invert(int n, const double A[N_COILS][N_COILS], double inv[N_COILS][N_COILS]) {
    double M[N_COILS][N_COILS], tmp;
    int c, r, j;
    for (r = 0; r < n; r++)
        for (j = 0; j < n; j++) {
            M[r][j] = A[r][j];
            inv[r][j] = r == j ? 1.0 : 0.0;
        }
    for (c = 0; c < n; c++) {
        int piv = c;
        double p;
        for (r = c + 1; r < n; r++)
            if (fabs(M[r][c]) > fabs(M[piv][c])) piv = r;
        for (j = 0; j < n; j++) {
            tmp = M[c][j]; M[c][j] = M[piv][j]; M[piv][j] = tmp;
            tmp = inv[c][j]; inv[c][j] = inv[piv][j]; inv[piv][j] = tmp;
        }
        p = M[c][c];
        for (j = 0; j < n; j++) {
            M[c][j] /= p;
            inv[c][j] /= p;
        }
        for (r = 0; r < n; r++) {
            double f = M[r][c];
            if (r != c && f != 0.0)
                for (j = 0; j < n; j++) {
                    M[r][j] -= f * M[c][j];
                    inv[r][j] -= f * inv[c][j];
                }
        }
    }
}

int check_mover_inductance(const double Lm[N_COILS][N_COILS], char *msg) {
    if (positive_definite(N_COILS, Lm)) return 0;
    snprintf(msg, MESSAGE_MAX, "parameter M_units = true: the mover's inductance matrix (L_coil, "
             "M_adjacent, M_outer and the coupling between units) is not positive definite");
    return 1;
}

int current_loop_couple(CurrentLoop *cl, const double coupling[N_COILS][N_COILS], char *msg) {
    inductance_matrix(cl->L, cl->M_adjacent, cl->M_outer, coupling, cl->Lfull);
    if (check_mover_inductance((const double (*)[N_COILS])cl->Lfull, msg)) return 1;
    cl->full = 1;
    return 0;
}

void current_loop_inductance_inverse(const CurrentLoop *cl, double Linv[N_COILS][N_COILS]) {
    double Lm[N_COILS][N_COILS];
    if (cl->full) memcpy(Lm, cl->Lfull, sizeof Lm);
    else inductance_matrix(cl->L, cl->M_adjacent, cl->M_outer, NULL, Lm);
    invert(N_COILS, (const double (*)[N_COILS])Lm, Linv);
}

void current_rate(const double Linv[N_COILS][N_COILS], const double i[N_COILS],
                  const double u[N_COILS], const double emf[N_COILS], const double R[N_COILS],
                  double di[N_COILS]) {
    double v[N_COILS];
    int j, k;
    for (j = 0; j < N_COILS; j++) v[j] = u[j] - emf[j] - R[j] * i[j];
    for (j = 0; j < N_COILS; j++) {
        double s = 0.0;
        for (k = 0; k < N_COILS; k++) s += Linv[j][k] * v[k];
        di[j] = s;
    }
}
