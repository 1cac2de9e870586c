/* Shared by the flat test entry points in this folder (every *.c here is compiled into one
 * library with models/native/src by the physics_lib fixture of tests/conftest.py). */
#ifndef TESTAPI_H
#define TESTAPI_H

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

#endif
