#include "domain.h"

#include <math.h>
#include <stdio.h>

#include "message.h"

static const char *const POSE[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
static const char *const RATES[6] = {"vx", "vy", "vz", "wx", "wy", "wz"};
static const char *const COILS[12] = {"A1", "A2", "A3", "B1", "B2", "B3",
                                      "C1", "C2", "C3", "D1", "D2", "D3"};

/* ln(1.01) / k [m] */
static double domain_below_tolerance(const MotorParams *p) {
    return log1p(FIELD_EXCESS) / motor_k(p);
}

/* one pole pitch [m] */
static double domain_z_max(const MotorParams *p) { return p->tau; }

void domain_coil_outline(const MotorParams *p, double out[N_OUTLINE][2]) {
    double along = p->L_side / 2 + p->c_bundle / 2;
    double across = 4 * p->tau / 3 + p->side_spacing / 2 + p->c_bundle / 2;
    double units[4][4] = {{0.0, p->Y0, across, along}, {p->X0, 0.0, along, across},
                          {0.0, -p->Y0, across, along}, {-p->X0, 0.0, along, across}};
    int u;
    for (u = 0; u < 4; u++) {
        double cx = units[u][0], cy = units[u][1], hx = units[u][2], hy = units[u][3];
        out[4 * u][0] = cx + hx; out[4 * u][1] = cy + hy;
        out[4 * u + 1][0] = cx - hx; out[4 * u + 1][1] = cy + hy;
        out[4 * u + 2][0] = cx - hx; out[4 * u + 2][1] = cy - hy;
        out[4 * u + 3][0] = cx + hx; out[4 * u + 3][1] = cy - hy;
    }
}

/* how far the lowest of n bottom-face points sits below the origin [m] */
static double domain_drop(double roll, double pitch, int n, const double pts[][2]) {
    double a = cos(pitch) * sin(roll), b = sin(pitch), d = -INFINITY;
    int j;
    for (j = 0; j < n; j++) {
        double v = b * pts[j][0] - a * pts[j][1];
        if (v > d) d = v;
    }
    return d;
}

int domain_current_error(const double i_cmd[12], char *msg) {
    char r[32];
    int j;
    for (j = 0; j < 12; j++)
        if (!isfinite(i_cmd[j])) {
            snprintf(msg, MESSAGE_MAX, "input i_%s = %s is not finite", COILS[j],
                     repr_double(i_cmd[j], r));
            return 1;
        }
    return 0;
}

int domain_state_error(const MotorParams *p, const double q[6], const double twist[6],
                       int n_foot, const double foot[][2], const double coils[N_OUTLINE][2],
                       char *msg) {
    char r[32];
    double tol = domain_below_tolerance(p), low;
    int j;
    for (j = 0; j < 12; j++) {
        double v = j < 6 ? q[j] : twist[j - 6];
        if (!isfinite(v)) {
            snprintf(msg, MESSAGE_MAX, "%s = %s is not finite (the integration diverged)",
                     j < 6 ? POSE[j] : RATES[j - 6], repr_double(v, r));
            return 1;
        }
    }
    low = domain_drop(q[3], q[4], n_foot, foot) - q[2];
    if (low > tol) {
        snprintf(msg, MESSAGE_MAX, "z = %.6g m: the footprint's lowest point is %.3g m below "
                 "the stator surface (the contact failed; tolerance %.3g m)", q[2], low, tol);
        return 1;
    }
    low = domain_drop(q[3], q[4], N_OUTLINE, coils) - q[2];
    if (low > tol) {
        snprintf(msg, MESSAGE_MAX, "roll = %.6g rad, pitch = %.6g rad: tilt beyond the "
                 "footprint, the coils' lowest point is %.3g m below the stator surface (the "
                 "field model holds above the magnets; tolerance %.3g m)", q[3], q[4], low, tol);
        return 1;
    }
    if (q[2] > domain_z_max(p)) {
        snprintf(msg, MESSAGE_MAX, "z = %.6g m is beyond the field model's range (z <= tau = "
                 "%.6g m)", q[2], domain_z_max(p));
        return 1;
    }
    return 0;
}
