/* Shared by the flat test entry points in this folder (every *.c here is compiled into one
 * library with models/native/src by the physics_lib fixture of tests/conftest.py). */
#ifndef TESTAPI_H
#define TESTAPI_H

#include "dynamics.h"
#include "params.h"

#if defined(_WIN32)
#define API __declspec(dllexport)
#else
#define API __attribute__((visibility("default")))
#endif

/* p: tau K_f0 K2 K3 m g R n_turns h_coil L_side c_bundle side_spacing Y0 X0 Ixx Iyy Izz
 * field_model halbach_order coil_model (the options as their C enum values), the order of
 * PARAM_ORDER in tests/test_native_physics.py */
MotorParams params_of(const double *p);

/* The body of a mover with these parameters, free DOFs (6) and restitution. */
Body body_of(const MotorParams *m, const int *free_, double restitution);

/* Steps mv n times with currents (n, 12) and step h; out per step (MOVER_ROW values): q (6)
 * qd (6) contact v_impact touchdowns contact_force. */
#define MOVER_ROW 16
void mover_rows(Mover *mv, const double *currents, int n, double h, double *out);

#endif
