/* The motor's parameters and what follows from them (mirrors src/maglev/params.py). */
#ifndef PARAMS_H
#define PARAMS_H

#include "names.h"

#define PI 3.141592653589793

enum { FIELD_FIRST_HARMONIC = 0, FIELD_HALBACH = 1 };   /* MotorParams.field_model */
enum { COIL_BARS = 0, COIL_TURNS = 1 };                 /* MotorParams.coil_model */
#define HALBACH_ORDER_MAX 32                           /* = HALBACH_ORDER (halbach_modes.h) */

typedef struct {
    double tau, K_f0, K2, K3, m, g, R;
    int n_turns;
    double h_coil, L_side, c_bundle, side_spacing, Y0, X0, Ixx, Iyy, Izz;
    int field_model, halbach_order, coil_model;       /* plant options; 0, 32, 0: the paper */
} MotorParams;

/* field_model and coil_model from their names ("first_harmonic" | "halbach", "bars" |
 * "turns"): 0 ok, else non-zero with Python's message */
int motor_params_set_models(MotorParams *p, const char *field_model, const char *coil_model,
                            char *msg);

/* 0 if valid, else non-zero with a message naming the parameter (msg: MESSAGE_MAX bytes). */
int motor_params_check(const MotorParams *p, char *msg);
double motor_k(const MotorParams *p);               /* pi / tau [1/m] */
double motor_B0(const MotorParams *p);              /* field amplitude giving K(0) = K_f0 [T] */

/* v as Python's repr() writes it (shortest round trip), so that both flavours' messages
 * read alike; out: at least 32 bytes */
const char *repr_double(double v, char *out);

/* the checks the physics files share; each writes "parameter <name> = <v> ..." */
int check_finite(const char *name, double v, char *msg);
int check_positive(const char *name, double v, char *msg);          /* finite and > 0 */
int check_non_negative(const char *name, double v, char *msg);      /* finite and >= 0 */
int check_non_zero(const char *name, double v, char *msg);          /* finite and != 0 */

#endif
