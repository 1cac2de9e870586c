#include "electrics.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "message.h"
#include "params.h"

void loop_gains(double L_hat, double R_hat, double bandwidth, double *Kp, double *Ki) {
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
