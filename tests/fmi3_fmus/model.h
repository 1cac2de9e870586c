/*
 * The contract between a model file (BouncingBall.c, VanDerPol.c, ...) and the FMI 3.0
 * co-simulation glue written once for all of them (fmi3_glue.c).
 *
 * fmi3_build.py generates model_vars.h from the model's declaration: MODEL_GUID, for each
 * variable VR_<name> (its value reference) and IX_<name> (its index in the instance's array
 * of its type), the counts N_FLOAT32 .. N_BINARY and, under FMI3_GLUE_TABLES, the tables the
 * glue needs (type, index, causality, variability and start value of every variable).
 *
 * A model file defines
 *     size_t model_state_size(void);                 bytes of its own state (m->state)
 *     int model_exit_initialization(Instance *m);    outputs from parameters and inputs
 *     void model_inputs_changed(Instance *m);        after every successful fmi3Set*
 *     int model_do_step(Instance *m, double t, double h, Step *s);
 * The int functions return 0 on success, else they have called fmu_error() and the glue
 * returns fmi3Error. model_do_step advances m from t to t + h; it may set s->terminate (the
 * FMU asks to end the simulation) and s->t_reached < t + h (an early return, only when
 * s->early_return_allowed).
 */
#ifndef FMI3_TEST_MODEL_H
#define FMI3_TEST_MODEL_H

#include <stddef.h>

#include "fmi3Functions.h"

enum { T_FLOAT32, T_FLOAT64, T_INT8, T_UINT8, T_INT16, T_UINT16, T_INT32, T_UINT32, T_INT64,
       T_UINT64, T_BOOLEAN, T_STRING, T_BINARY };
enum { C_PARAMETER, C_INPUT, C_OUTPUT, C_LOCAL, C_INDEPENDENT };
enum { V_FIXED, V_TUNABLE, V_DISCRETE, V_CONTINUOUS };
enum { I_NONE, I_EXACT, I_APPROX, I_CALCULATED };

/* one row of the generated table VARS[value reference] */
typedef struct VarInfo {
    int type, index, causality, variability, initial;
    const char *name;
} VarInfo;

#include "model_vars.h"

typedef enum { S_INSTANTIATED, S_INITIALIZATION, S_STEP, S_TERMINATED, S_ERROR } Mode;

typedef struct Instance {
    /* one array per FMI 3 type, indexed by IX_<name>; + 1: no zero-length arrays in C99 */
    fmi3Float32 f32[N_FLOAT32 + 1];
    fmi3Float64 f64[N_FLOAT64 + 1];
    fmi3Int8 i8[N_INT8 + 1];
    fmi3UInt8 u8[N_UINT8 + 1];
    fmi3Int16 i16[N_INT16 + 1];
    fmi3UInt16 u16[N_UINT16 + 1];
    fmi3Int32 i32[N_INT32 + 1];
    fmi3UInt32 u32[N_UINT32 + 1];
    fmi3Int64 i64[N_INT64 + 1];
    fmi3UInt64 u64[N_UINT64 + 1];
    fmi3Boolean b[N_BOOLEAN + 1];
    char *str[N_STRING + 1];
    fmi3Byte *bin[N_BINARY + 1];
    size_t bin_size[N_BINARY + 1];
    double time;                 /* the independent variable `time` (value reference 0) */
    Mode mode;
    int stop_requested;          /* a step returned terminateSimulation */
    int early_return_allowed;
    void *state;                 /* the model's own state, model_state_size() bytes */
    char name[128];
    fmi3Boolean logging;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Instance;

typedef struct Step {
    int early_return_allowed;    /* in: fmi3InstantiateCoSimulation's earlyReturnAllowed */
    int terminate;               /* out: terminateSimulation */
    double t_reached;            /* out: preset to t + h */
} Step;

size_t model_state_size(void);
int model_exit_initialization(Instance *m);
void model_inputs_changed(Instance *m);
int model_do_step(Instance *m, double t, double h, Step *s);

/* log through the importer's callback: an error (category logStatusError) or, when
 * logging is on, a message of category logEvents */
void fmu_error(Instance *m, const char *fmt, ...);
void fmu_event(Instance *m, const char *fmt, ...);

/* the value of variable <name> of type Float64 etc., as an lvalue */
#define F32(m, name) ((m)->f32[IX_##name])
#define F64(m, name) ((m)->f64[IX_##name])
#define I32(m, name) ((m)->i32[IX_##name])
#define BOOL(m, name) ((m)->b[IX_##name])

#endif
