#include "strategy.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "message.h"
#include "params.h"

static double false_gap(double z_ce, double tau) {
    double kz = PI * z_ce / tau;
    return (tau / PI) * log(kz / -expm1(-kz));
}

/* The bracket of Eq (12), v^2 / 2g, with z_cf of Eq (14) substituted exactly, written about
 * whichever end is nearer so that it keeps its relative accuracy where it vanishes. */
static double energy(double z, double z_ce, double tau) {
    double k = PI / tau, A = z_ce / -expm1(-k * z_ce);
    if (z > z_ce / 2) return A * exp(-k * z_ce) * -expm1(k * (z_ce - z)) + (z_ce - z);
    return -A * expm1(-k * z) - z;
}

typedef struct { double z_ce, tau, g; } RunArgs;

/* z = z_ce (1 - cos th)/2 makes the integrand of Eq 15 smooth on [0, pi] */
static double run_integrand(double th, const RunArgs *a) {
    double z = a->z_ce * (1 - cos(th)) / 2, zz = z * (a->z_ce - z);
    return sqrt(zz / (2 * a->g * energy(z, a->z_ce, a->tau)));
}

/* Composite 10-point Gauss-Legendre on n panels of [0, pi] (nodes never touch the ends,
 * where the integrand is 0/0). */
static double gauss_legendre(const RunArgs *a, int n) {
    static const double x[5] = {0.14887433898163122, 0.4333953941292472, 0.6794095682990244,
                                0.8650633666889845, 0.9739065285171717};
    static const double w[5] = {0.2955242247147528, 0.2692667193099965, 0.219086362515982,
                                0.1494513491505804, 0.06667134430868814};
    double h = PI / n, sum = 0.0;
    int p, j;
    for (p = 0; p < n; p++) {
        double mid = (p + 0.5) * h, part = 0.0;
        for (j = 0; j < 5; j++)
            part += w[j] * (run_integrand(mid - 0.5 * h * x[j], a) +
                            run_integrand(mid + 0.5 * h * x[j], a));
        sum += 0.5 * h * part;
    }
    return sum;
}

static double run_time(double z_ce, double tau, double g) {
    RunArgs a;
    double prev, cur;
    int n;
    a.z_ce = z_ce; a.tau = tau; a.g = g;
    prev = gauss_legendre(&a, 4);
    for (n = 8; n <= 4096; n *= 2) {      /* halve the panels until two agree to 1e-14 */
        cur = gauss_legendre(&a, n);
        if (fabs(cur - prev) <= 1e-14 * fabs(cur)) return cur;
        prev = cur;
    }
    return cur;
}

static double rise_speed(double z, double z_ce, double tau, double g) {
    return sqrt(2 * g * fmax(energy(z, z_ce, tau), 0.0));
}

/* Eq 26 with z_cf = false_gap(z_ce, tau) already derived */
static double power_at(double z, double z_ce, double z_cf, double tau, double m, double g) {
    double k = PI / tau;
    return m * g * exp(k * (z_cf - z)) * rise_speed(z, z_ce, tau, g);
}

/* Eq 27 with z_cf already derived */
static double max_power_at(double z_ce, double z_cf, double tau, double m, double g) {
    return power_at(z_cf, z_ce, z_cf, tau, m, g);
}

double rise_power(double z, double z_ce, double tau, double m, double g) {
    return power_at(z, z_ce, false_gap(z_ce, tau), tau, m, g);
}

double max_power(double z_ce, double tau, double m, double g) {
    return max_power_at(z_ce, false_gap(z_ce, tau), tau, m, g);
}

Plan plan(double z_ce, double dT_frac, double tau, double m, double g) {
    Plan p;
    p.z_cf = false_gap(z_ce, tau);          /* derived once */
    p.t_run = run_time(z_ce, tau, g);
    p.dT = dT_frac * p.t_run;
    p.P_zmax = max_power_at(z_ce, p.z_cf, tau, m, g);
    return p;
}

double power_accuracy(double power_err, double P_zmax) { return power_err * P_zmax; }

static void append(char *msg, int *count, const char *text) {
    size_t len = strlen(msg);
    if ((*count)++ > 0 && len + 2 < MESSAGE_MAX) { strcat(msg, "; "); len += 2; }
    if (len < MESSAGE_MAX) strncat(msg, text, MESSAGE_MAX - len - 1);
}

int check_conditions(double t_run, double dT, double t_c, double P_zt, double P_zmin,
                     double P_zmax, char *msg) {
    char line[256];
    int count = 0;
    msg[0] = '\0';
    if (!(dT <= MUCH_SMALLER * t_run)) {
        snprintf(line, sizeof line, "condition 1 (Delta T << t_run, read as Delta T <= 0.1 "
                 "t_run) violated: Delta T = %.6g s, t_run = %.6g s", dT, t_run);
        append(msg, &count, line);
    }
    if (!(t_c < 0.4 * dT)) {
        snprintf(line, sizeof line, "condition 2 (t_c < 2/5 Delta T) violated: t_c = %.6g s, "
                 "2/5 Delta T = %.6g s", t_c, 0.4 * dT);
        append(msg, &count, line);
    }
    if (!(P_zt < P_zmin)) {
        snprintf(line, sizeof line, "condition 3 (P_zt < P_zmin) violated: P_zt = %.6g W, "
                 "P_zmin = %.6g W", P_zt, P_zmin);
        append(msg, &count, line);
    }
    if (!(P_zmin < P_zmax / 10)) {
        snprintf(line, sizeof line, "condition 4 (P_zmin < P_zmax / 10) violated: P_zmin = "
                 "%.6g W, P_zmax / 10 = %.6g W", P_zmin, P_zmax / 10);
        append(msg, &count, line);
    }
    return count;
}
