#include "params.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "message.h"

const char *repr_double(double v, char *out) {
    int p;
    char *e;
    if (isnan(v)) return strcpy(out, "nan");
    if (isinf(v)) return strcpy(out, v > 0 ? "inf" : "-inf");
    for (p = 1; p < 17; p++) {
        snprintf(out, 32, "%.*g", p, v);
        if (strtod(out, NULL) == v) break;
    }
    snprintf(out, 32, "%.*g", p, v);
    e = strchr(out, 'e');
    if (e) {
        int exp = atoi(e + 1);
        if (exp >= -4 && exp < 16)      /* Python writes these without an exponent */
            snprintf(out, 32, "%.*f", p - 1 - exp > 0 ? p - 1 - exp : 0, v);
        else
            return out;
    }
    if (!strchr(out, '.')) strcat(out, ".0");
    return out;
}

static int fail(char *msg, const char *name, double v, const char *what) {
    char r[32];
    snprintf(msg, MESSAGE_MAX, "parameter %s = %s %s", name, repr_double(v, r), what);
    return 1;
}

int check_finite(const char *name, double v, char *msg) {
    return isfinite(v) ? 0 : fail(msg, name, v, "is not a finite number");
}

int check_positive(const char *name, double v, char *msg) {
    return isfinite(v) && v > 0 ? 0 : fail(msg, name, v, "must be a finite number > 0");
}

int check_non_negative(const char *name, double v, char *msg) {
    return isfinite(v) && v >= 0 ? 0 : fail(msg, name, v, "must be a finite number >= 0");
}

int check_non_zero(const char *name, double v, char *msg) {
    return isfinite(v) && v != 0 ? 0 : fail(msg, name, v, "must be finite and non-zero");
}

/* the order and wording of MotorParams.__post_init__ */
int motor_params_check(const MotorParams *p, char *msg) {
    const char *all_names[] = {"tau", "K_f0", "K2", "K3", "m", "g", "R", "h_coil", "L_side",
                               "c_bundle", "side_spacing", "Y0", "X0", "Ixx", "Iyy", "Izz"};
    const double all[] = {p->tau, p->K_f0, p->K2, p->K3, p->m, p->g, p->R, p->h_coil,
                          p->L_side, p->c_bundle, p->side_spacing, p->Y0, p->X0, p->Ixx,
                          p->Iyy, p->Izz};
    const char *pos_names[] = {"tau", "m", "g", "R", "h_coil", "L_side", "c_bundle",
                               "side_spacing", "Ixx", "Iyy", "Izz"};
    const double pos[] = {p->tau, p->m, p->g, p->R, p->h_coil, p->L_side, p->c_bundle,
                          p->side_spacing, p->Ixx, p->Iyy, p->Izz};
    char r1[32], r2[32];
    size_t j;
    for (j = 0; j < sizeof all / sizeof all[0]; j++)
        if (check_finite(all_names[j], all[j], msg)) return 1;
    for (j = 0; j < sizeof pos / sizeof pos[0]; j++) {
        if (j == 4 && p->n_turns <= 0) {        /* Python checks n_turns after R */
            snprintf(msg, MESSAGE_MAX, "parameter n_turns = %d must be > 0", p->n_turns);
            return 1;
        }
        if (!(pos[j] > 0)) return fail(msg, pos_names[j], pos[j], "must be > 0");
    }
    {
        const char *nz_names[] = {"Y0", "X0", "K_f0", "K3"};
        const double nz[] = {p->Y0, p->X0, p->K_f0, p->K3};
        for (j = 0; j < 4; j++)
            if (nz[j] == 0) {
                snprintf(msg, MESSAGE_MAX, "parameter %s = 0 must be non-zero", nz_names[j]);
                return 1;
            }
    }
    if (!(p->c_bundle < p->side_spacing)) {
        snprintf(msg, MESSAGE_MAX, "parameter c_bundle = %s must be smaller than "
                 "side_spacing = %s (the sides would overlap)", repr_double(p->c_bundle, r1),
                 repr_double(p->side_spacing, r2));
        return 1;
    }
    if (p->field_model != FIELD_FIRST_HARMONIC && p->field_model != FIELD_HALBACH) {
        snprintf(msg, MESSAGE_MAX, "parameter field_model = %d must be one of first_harmonic, "
                 "halbach", p->field_model);
        return 1;
    }
    if (p->coil_model != COIL_BARS && p->coil_model != COIL_TURNS) {
        snprintf(msg, MESSAGE_MAX, "parameter coil_model = %d must be one of bars, turns",
                 p->coil_model);
        return 1;
    }
    if (!(p->halbach_order >= 1 && p->halbach_order <= HALBACH_ORDER_MAX)) {
        snprintf(msg, MESSAGE_MAX, "parameter halbach_order = %d must be an integer in "
                 "[1, %d] (the fitted table's order)", p->halbach_order, HALBACH_ORDER_MAX);
        return 1;
    }
    return 0;
}

static int model_of(const char *name, const char *v, const char *a, const char *b, int *out,
                    char *msg) {
    if (strcmp(v, a) == 0) *out = 0;
    else if (strcmp(v, b) == 0) *out = 1;
    else {
        snprintf(msg, MESSAGE_MAX, "parameter %s = '%s' must be one of %s, %s", name, v, a, b);
        return 1;
    }
    return 0;
}

int motor_params_set_models(MotorParams *p, const char *field_model, const char *coil_model,
                            char *msg) {
    return model_of("field_model", field_model, "first_harmonic", "halbach", &p->field_model,
                    msg) ||
           model_of("coil_model", coil_model, "bars", "turns", &p->coil_model, msg);
}

double motor_k(const MotorParams *p) { return PI / p->tau; }

/* sinc(kc/2) (1 - e^{-kh})/(kh) */
static double motor_bundle_factor(const MotorParams *p) {
    double x = motor_k(p) * p->c_bundle / 2, kh = motor_k(p) * p->h_coil;
    return sin(x) / x * (-expm1(-kh)) / kh;
}

double motor_B0(const MotorParams *p) {
    double lever = sin(motor_k(p) * p->side_spacing / 2);
    return fabs(p->K_f0) / (2 * p->n_turns * p->L_side * lever * motor_bundle_factor(p));
}
