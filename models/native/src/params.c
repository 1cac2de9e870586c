#include "params.h"

#include <math.h>
#include <stdio.h>

#include "message.h"

int check_finite(const char *name, double v, char *msg) {
    if (isfinite(v)) return 0;
    snprintf(msg, MESSAGE_MAX, "parameter %s = %g is not a finite number", name, v);
    return 1;
}

int check_positive(const char *name, double v, char *msg) {
    if (isfinite(v) && v > 0) return 0;
    snprintf(msg, MESSAGE_MAX, "parameter %s = %.17g must be a finite number > 0", name, v);
    return 1;
}

int check_non_negative(const char *name, double v, char *msg) {
    if (isfinite(v) && v >= 0) return 0;
    snprintf(msg, MESSAGE_MAX, "parameter %s = %.17g must be a finite number >= 0", name, v);
    return 1;
}

int check_non_zero(const char *name, double v, char *msg) {
    if (isfinite(v) && v != 0) return 0;
    snprintf(msg, MESSAGE_MAX, "parameter %s = %.17g must be finite and non-zero", name, v);
    return 1;
}

int motor_params_check(const MotorParams *p, char *msg) {
    const char *pos_names[] = {"tau", "m", "g", "R", "h_coil", "L_side", "c_bundle",
                               "side_spacing", "Ixx", "Iyy", "Izz"};
    const double pos[] = {p->tau, p->m, p->g, p->R, p->h_coil, p->L_side, p->c_bundle,
                          p->side_spacing, p->Ixx, p->Iyy, p->Izz};
    size_t j;
    for (j = 0; j < sizeof pos / sizeof pos[0]; j++)
        if (check_positive(pos_names[j], pos[j], msg)) return 1;
    if (p->n_turns <= 0) {
        snprintf(msg, MESSAGE_MAX, "parameter n_turns = %d must be > 0", p->n_turns);
        return 1;
    }
    if (check_non_zero("Y0", p->Y0, msg) || check_non_zero("X0", p->X0, msg) ||
        check_non_zero("K_f0", p->K_f0, msg) || check_non_zero("K3", p->K3, msg) ||
        check_finite("K2", p->K2, msg))
        return 1;
    if (!(p->c_bundle < p->side_spacing)) {
        snprintf(msg, MESSAGE_MAX, "parameter c_bundle = %.17g must be smaller than "
                 "side_spacing = %.17g (the sides would overlap)", p->c_bundle, p->side_spacing);
        return 1;
    }
    return 0;
}

double motor_k(const MotorParams *p) { return PI / p->tau; }

double motor_bundle_factor(const MotorParams *p) {
    double x = motor_k(p) * p->c_bundle / 2, kh = motor_k(p) * p->h_coil;
    return sin(x) / x * (-expm1(-kh)) / kh;
}

double motor_B0(const MotorParams *p) {
    double lever = sin(motor_k(p) * p->side_spacing / 2);
    return fabs(p->K_f0) / (2 * p->n_turns * p->L_side * lever * motor_bundle_factor(p));
}
