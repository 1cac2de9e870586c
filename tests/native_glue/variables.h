/* Hand-written stand-in for the variables.h that models/build_native.py generates: the
 * Toy model of tests/test_native_glue.py. The test's modelDescription.xml must agree. */
#ifndef VARIABLES_H
#define VARIABLES_H

#define MODEL_IDENTIFIER_STRING "Toy"
#define MODEL_GUID "{5c8e1a52-4d0f-4c1e-9a77-0e3f2b6d9c11}"

#define N_VARIABLES 8
#define N_STRINGS 2

#define VR_gain 0
#define VR_n 1
#define VR_flag 2
#define VR_label 3
#define VR_u 4
#define VR_y 5
#define VR_count 6
#define VR_tag 7

#define SLOT_label 0
#define SLOT_tag 1

#define GROUP_io VR_u       /* u, y: consecutive Reals */
#define GROUP_io_SIZE 2

/* Every file including model.h gets this table; a model file need not use it. */
#if defined(__GNUC__)
#define VARIABLES_MAYBE_UNUSED __attribute__((unused))
#else
#define VARIABLES_MAYBE_UNUSED
#endif

static const VariableInfo VARIABLES[N_VARIABLES] VARIABLES_MAYBE_UNUSED = {
    {"gain", TYPE_REAL, CAUSALITY_PARAMETER, 2.0, 0, NULL, -1},
    {"n", TYPE_INTEGER, CAUSALITY_PARAMETER, 0.0, 10, NULL, -1},
    {"flag", TYPE_BOOLEAN, CAUSALITY_PARAMETER, 0.0, 0, NULL, -1},
    {"label", TYPE_STRING, CAUSALITY_PARAMETER, 0.0, 0, "toy", SLOT_label},
    {"u", TYPE_REAL, CAUSALITY_INPUT, 1.0, 0, NULL, -1},
    {"y", TYPE_REAL, CAUSALITY_OUTPUT, 0.0, 0, NULL, -1},
    {"count", TYPE_INTEGER, CAUSALITY_OUTPUT, 0.0, 0, NULL, -1},
    {"tag", TYPE_STRING, CAUSALITY_OUTPUT, 0.0, 0, "", SLOT_tag},
};

#endif
