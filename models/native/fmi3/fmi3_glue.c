/*
 * FMI 3.0 co-simulation glue, compiled together with one model file (see ../fmi2/model.h:
 * the same contract as the FMI 2 glue, so every model file builds unchanged with either).
 *
 * Types: Float64 <-> Values.r, Int32 <-> Values.i, Boolean <-> Values.i (0/1), String <->
 * Values.s; value references are the FMI 2 ones (0 .. N_VARIABLES-1), and the independent
 * variable time that FMI 3 requires is TIME_VR = N_VARIABLES (Float64, get only).
 * Co-simulation only: the Model Exchange and Scheduled Execution entry points, event mode,
 * clocks, binaries and the other numeric types report fmi3Error with a logged message.
 *
 * As in the FMI 2 glue: a host mistake (wrong value reference, wrong phase) returns
 * fmi3Error and changes nothing; a failure of the model itself puts the instance into the
 * error phase (only getters, fmi3Reset and fmi3FreeInstance then). No writable globals.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "model.h"

#if defined(__GNUC__)
#define PRINTF_LIKE(f, a) __attribute__((format(printf, f, a)))
#else
#define PRINTF_LIKE(f, a)
#endif

typedef enum {
    P_INSTANTIATED = 1,
    P_INITIALIZATION = 2,
    P_STEP = 4,
    P_TERMINATED = 8,
    P_ERROR = 16
} Phase;

#define ALL_PHASES 31u
#define NOT_ERROR (ALL_PHASES & ~(unsigned)P_ERROR)
#define CAN_SET (P_INSTANTIATED | P_INITIALIZATION | P_STEP)

typedef struct {
    char *name;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
    int debug;                  /* logAll messages on */
    Phase phase;
    double start_time;
    double time;
    Values v;
    void *state;                /* MODEL_STATE_SIZE bytes */
} Instance;

/* fmi3FMUState: everything the continuation of a run depends on. */
#define STATE_MAGIC 0x46334753u
typedef struct {
    unsigned magic;
    Phase phase;
    double start_time;
    double time;
    Values v;
    unsigned char state[];      /* MODEL_STATE_SIZE bytes */
} SavedState;

#define TIME_VR ((fmi3ValueReference)N_VARIABLES)

static const char *const FMI3_TYPE[] = {"Float64", "Int32", "Boolean", "String"};

static const char *phase_text(Phase p) {
    switch (p) {
    case P_INSTANTIATED: return "instantiated";
    case P_INITIALIZATION: return "initialization mode";
    case P_STEP: return "step mode";
    case P_TERMINATED: return "terminated";
    default: return "error";
    }
}

/* ---- logging (FMI 3 messages are plain text, not printf formats) ---- */

static void vsend(fmi3LogMessageCallback logger, fmi3InstanceEnvironment env,
                  fmi3Status status, const char *category, const char *fmt, va_list ap) {
    char text[MESSAGE_MAX + 512];
    if (!logger) return;
    vsnprintf(text, sizeof text, fmt, ap);
    text[sizeof text - 1] = '\0';
    logger(env, status, category, text);
}

static void PRINTF_LIKE(3, 4)
send_early(fmi3LogMessageCallback logger, fmi3InstanceEnvironment env, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsend(logger, env, fmi3Error, "logStatusError", fmt, ap);
    va_end(ap);
}

static void PRINTF_LIKE(4, 5)
log_to(const Instance *inst, fmi3Status status, const char *category, const char *fmt, ...) {
    va_list ap;
    if (status == fmi3OK && !inst->debug) return;
    va_start(ap, fmt);
    vsend(inst->logger, inst->env, status, category, fmt, ap);
    va_end(ap);
}

#define LOG_ERR(inst, ...) log_to(inst, fmi3Error, "logStatusError", __VA_ARGS__)
#define LOG_WARN(inst, ...) log_to(inst, fmi3Warning, "logStatusWarning", __VA_ARGS__)
#define LOG_ALL(inst, ...) log_to(inst, fmi3OK, "logAll", __VA_ARGS__)

static Instance *check_phase(fmi3Instance c, const char *fn, unsigned allowed) {
    Instance *inst = (Instance *)c;
    if (!inst) return NULL;
    if (!((unsigned)inst->phase & allowed)) {
        LOG_ERR(inst, "%s is not allowed in phase '%s'", fn, phase_text(inst->phase));
        return NULL;
    }
    return inst;
}

/* ---- values ---- */

static void set_text(char *dst, const char *src) {
    size_t n = src ? strlen(src) : 0;
    if (n > STRING_MAX - 1) n = STRING_MAX - 1;
    if (n) memcpy(dst, src, n);
    dst[n] = '\0';
}

static void to_start(Instance *inst) {
    int vr;
    memset(&inst->v, 0, sizeof inst->v);
    for (vr = 0; vr < N_VARIABLES; vr++) {
        const VariableInfo *var = &VARIABLES[vr];
        if (var->type == TYPE_REAL) inst->v.r[vr] = var->start_real;
        else if (var->type == TYPE_STRING) set_text(inst->v.s[var->slot], var->start_string);
        else inst->v.i[vr] = var->start_int;
    }
    memset(inst->state, 0, MODEL_STATE_SIZE);
    inst->start_time = 0.0;
    inst->time = 0.0;
    inst->phase = P_INSTANTIATED;
}

static int table_ok(fmi3LogMessageCallback logger, fmi3InstanceEnvironment env) {
    int vr;
    for (vr = 0; vr < N_VARIABLES; vr++) {
        const VariableInfo *var = &VARIABLES[vr];
        const char *bad = NULL;
        if (var->type < TYPE_REAL || var->type > TYPE_STRING) bad = "has an unknown type";
        else if (var->causality < CAUSALITY_PARAMETER || var->causality > CAUSALITY_OUTPUT)
            bad = "has an unknown causality";
        else if (var->type == TYPE_STRING && (var->slot < 0 || var->slot >= N_STRINGS))
            bad = "has a string slot outside Values.s";
        else if (var->type == TYPE_STRING && var->start_string &&
                 strlen(var->start_string) > STRING_MAX - 1)
            bad = "has a start value longer than STRING_MAX - 1";
        if (bad) {
            send_early(logger, env, "%s: variable table: %s (vr %d) %s",
                       MODEL_IDENTIFIER_STRING, var->name, vr, bad);
            return 0;
        }
    }
    return 1;
}

/* All references checked before anything is written: a refused call changes nothing.
 * Every variable is a scalar, so nValues must equal nValueReferences. */
static int refs_ok(Instance *inst, const char *fn, const fmi3ValueReference vr[], size_t nvr,
                   const void *values, size_t nvalues, int type, int setting) {
    size_t k;
    if (nvalues != nvr) {
        LOG_ERR(inst, "%s: nValues = %lu, but %lu scalar variables", fn, (unsigned long)nvalues,
            (unsigned long)nvr);
        return 0;
    }
    if (nvr == 0) return 1;
    if (!vr || !values) {
        LOG_ERR(inst, "%s: NULL value reference or value array with nValueReferences = %lu", fn,
            (unsigned long)nvr);
        return 0;
    }
    for (k = 0; k < nvr; k++) {
        const VariableInfo *var;
        if (vr[k] == TIME_VR && type == TYPE_REAL) {
            if (!setting) continue;
            LOG_ERR(inst, "%s: time (vr %u) is the independent variable and cannot be set",
                    fn, (unsigned)vr[k]);
            return 0;
        }
        if (vr[k] >= (fmi3ValueReference)N_VARIABLES) {
            LOG_ERR(inst, "%s: value reference %u does not exist (%s has %d variables)", fn,
                (unsigned)vr[k], MODEL_IDENTIFIER_STRING, N_VARIABLES);
            return 0;
        }
        var = &VARIABLES[vr[k]];
        if (var->type != type) {
            LOG_ERR(inst, "%s: variable %s (vr %u) is of type %s, not %s", fn, var->name,
                (unsigned)vr[k], FMI3_TYPE[var->type], FMI3_TYPE[type]);
            return 0;
        }
        if (!setting) continue;
        if (var->causality == CAUSALITY_OUTPUT) {
            LOG_ERR(inst, "%s: variable %s (vr %u) is an output and cannot be set", fn, var->name,
                (unsigned)vr[k]);
            return 0;
        }
        if (var->causality == CAUSALITY_PARAMETER &&
            !(inst->phase & (P_INSTANTIATED | P_INITIALIZATION))) {
            LOG_ERR(inst, "%s: parameter %s (vr %u) is fixed: it can only be set before "
                "fmi3ExitInitializationMode (phase is '%s')", fn, var->name, (unsigned)vr[k],
                phase_text(inst->phase));
            return 0;
        }
    }
    return 1;
}

/* ---- common functions ---- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                               size_t nCategories, const fmi3String categories[]) {
    Instance *inst = check_phase(instance, "fmi3SetDebugLogging", ALL_PHASES);
    size_t k;
    int all = nCategories == 0;
    fmi3Status status = fmi3OK;
    if (!inst) return fmi3Error;
    if (nCategories > 0 && !categories) {
        LOG_ERR(inst, "fmi3SetDebugLogging: NULL categories with nCategories = %lu",
            (unsigned long)nCategories);
        return fmi3Error;
    }
    for (k = 0; k < nCategories; k++) {
        const char *cat = categories[k] ? categories[k] : "(null)";
        if (strcmp(cat, "logAll") == 0) all = 1;
        else if (strcmp(cat, "logStatusWarning") != 0 && strcmp(cat, "logStatusDiscard") != 0 &&
                 strcmp(cat, "logStatusError") != 0 && strcmp(cat, "logStatusFatal") != 0) {
            LOG_WARN(inst, "fmi3SetDebugLogging: unknown log category '%s' ignored", cat);
            status = fmi3Warning;
        }
    }
    inst->debug = loggingOn && all;
    return status;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn;
    send_early(logMessage, instanceEnvironment,
               "%s supports co-simulation only, not model exchange", MODEL_IDENTIFIER_STRING);
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName,
                                               fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    send_early(logMessage, instanceEnvironment,
               "%s supports co-simulation only, not scheduled execution",
               MODEL_IDENTIFIER_STRING);
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName,
                                         fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    const char *name = instanceName ? instanceName : "";
    Instance *inst;
    size_t len = strlen(name);
    (void)resourcePath;         /* the models need no resources */
    (void)visible;
    (void)earlyReturnAllowed;   /* steps never return early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;   /* providesIntermediateUpdate is false */
    if (eventModeUsed) {
        send_early(logMessage, instanceEnvironment,
                   "%s has no event mode (hasEventMode is false): instantiate it with "
                   "eventModeUsed = false", MODEL_IDENTIFIER_STRING);
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        send_early(logMessage, instanceEnvironment,
                   "%s provides no intermediate variables", MODEL_IDENTIFIER_STRING);
        return NULL;
    }
    if (!instantiationToken || strcmp(instantiationToken, MODEL_GUID) != 0) {
        send_early(logMessage, instanceEnvironment,
                   "%s: wrong instantiation token %s (this binary is %s)",
                   MODEL_IDENTIFIER_STRING, instantiationToken ? instantiationToken : "(null)",
                   MODEL_GUID);
        return NULL;
    }
    if (!table_ok(logMessage, instanceEnvironment)) return NULL;
    inst = (Instance *)calloc(1, sizeof *inst);
    if (!inst) return NULL;
    inst->name = (char *)calloc(1, len + 1);
    inst->state = calloc(1, MODEL_STATE_SIZE > 0 ? MODEL_STATE_SIZE : 1);
    if (!inst->name || !inst->state) {
        send_early(logMessage, instanceEnvironment, "%s: out of memory",
                   MODEL_IDENTIFIER_STRING);
        free(inst->name);
        free(inst->state);
        free(inst);
        return NULL;
    }
    memcpy(inst->name, name, len + 1);
    inst->env = instanceEnvironment;
    inst->logger = logMessage;
    inst->debug = loggingOn ? 1 : 0;
    to_start(inst);
    LOG_ALL(inst, "fmi3InstantiateCoSimulation: %s '%s', token %s", MODEL_IDENTIFIER_STRING,
          inst->name, MODEL_GUID);
    return inst;
}

void fmi3FreeInstance(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (!inst) return;
    free(inst->state);
    free(inst->name);
    free(inst);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance *inst = check_phase(instance, "fmi3EnterInitializationMode", P_INSTANTIATED);
    (void)toleranceDefined;     /* fixed-step models */
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!inst) return fmi3Error;
    if (!isfinite(startTime)) {
        LOG_ERR(inst, "fmi3EnterInitializationMode: startTime = %g is not finite", startTime);
        return fmi3Error;
    }
    inst->start_time = startTime;
    inst->time = startTime;
    inst->phase = P_INITIALIZATION;
    return fmi3OK;
}

static fmi3Status failed(Instance *inst, const char *fn, char *msg) {
    msg[MESSAGE_MAX - 1] = '\0';
    LOG_ERR(inst, "%s", msg[0] ? msg : "the model failed without a message");
    LOG_ALL(inst, "%s failed; the instance accepts only getters, fmi3Reset and "
          "fmi3FreeInstance now", fn);
    inst->phase = P_ERROR;
    return fmi3Error;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Instance *inst = check_phase(instance, "fmi3ExitInitializationMode", P_INITIALIZATION);
    char msg[MESSAGE_MAX];
    if (!inst) return fmi3Error;
    msg[0] = '\0';
    if (model_initialize(&inst->v, inst->state, msg) != 0)
        return failed(inst, "fmi3ExitInitializationMode", msg);
    inst->time = inst->start_time;
    inst->phase = P_STEP;       /* no event mode: straight into step mode */
    LOG_ALL(inst, "fmi3ExitInitializationMode: initialized at t = %.17g", inst->time);
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    Instance *inst = check_phase(instance, "fmi3Terminate", P_STEP);
    if (!inst) return fmi3Error;
    inst->phase = P_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    Instance *inst = check_phase(instance, "fmi3Reset", ALL_PHASES);
    if (!inst) return fmi3Error;
    to_start(inst);
    LOG_ALL(inst, "fmi3Reset: start values restored");
    return fmi3OK;
}

/* ---- getting and setting the supported types ---- */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    Instance *inst = check_phase(instance, "fmi3GetFloat64", ALL_PHASES);
    size_t k;
    if (!inst || !refs_ok(inst, "fmi3GetFloat64", valueReferences, nValueReferences, values,
                          nValues, TYPE_REAL, 0))
        return fmi3Error;
    for (k = 0; k < nValueReferences; k++)
        values[k] = valueReferences[k] == TIME_VR ? inst->time : inst->v.r[valueReferences[k]];
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues) {
    Instance *inst = check_phase(instance, "fmi3GetInt32", ALL_PHASES);
    size_t k;
    if (!inst || !refs_ok(inst, "fmi3GetInt32", valueReferences, nValueReferences, values,
                          nValues, TYPE_INTEGER, 0))
        return fmi3Error;
    for (k = 0; k < nValueReferences; k++) values[k] = (fmi3Int32)inst->v.i[valueReferences[k]];
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Boolean values[], size_t nValues) {
    Instance *inst = check_phase(instance, "fmi3GetBoolean", ALL_PHASES);
    size_t k;
    if (!inst || !refs_ok(inst, "fmi3GetBoolean", valueReferences, nValueReferences, values,
                          nValues, TYPE_BOOLEAN, 0))
        return fmi3Error;
    for (k = 0; k < nValueReferences; k++) values[k] = inst->v.i[valueReferences[k]] != 0;
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, fmi3String values[], size_t nValues) {
    Instance *inst = check_phase(instance, "fmi3GetString", ALL_PHASES);
    size_t k;
    if (!inst || !refs_ok(inst, "fmi3GetString", valueReferences, nValueReferences, values,
                          nValues, TYPE_STRING, 0))
        return fmi3Error;
    for (k = 0; k < nValueReferences; k++)
        values[k] = inst->v.s[VARIABLES[valueReferences[k]].slot];
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    Instance *inst = check_phase(instance, "fmi3SetFloat64", CAN_SET);
    size_t k;
    if (!inst || !refs_ok(inst, "fmi3SetFloat64", valueReferences, nValueReferences, values,
                          nValues, TYPE_REAL, 1))
        return fmi3Error;
    for (k = 0; k < nValueReferences; k++) inst->v.r[valueReferences[k]] = values[k];
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues) {
    Instance *inst = check_phase(instance, "fmi3SetInt32", CAN_SET);
    size_t k;
    if (!inst || !refs_ok(inst, "fmi3SetInt32", valueReferences, nValueReferences, values,
                          nValues, TYPE_INTEGER, 1))
        return fmi3Error;
    for (k = 0; k < nValueReferences; k++) inst->v.i[valueReferences[k]] = (int)values[k];
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Boolean values[], size_t nValues) {
    Instance *inst = check_phase(instance, "fmi3SetBoolean", CAN_SET);
    size_t k;
    if (!inst || !refs_ok(inst, "fmi3SetBoolean", valueReferences, nValueReferences, values,
                          nValues, TYPE_BOOLEAN, 1))
        return fmi3Error;
    for (k = 0; k < nValueReferences; k++) inst->v.i[valueReferences[k]] = values[k] ? 1 : 0;
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const fmi3String values[], size_t nValues) {
    Instance *inst = check_phase(instance, "fmi3SetString", CAN_SET);
    size_t k, len;
    if (!inst || !refs_ok(inst, "fmi3SetString", valueReferences, nValueReferences, values,
                          nValues, TYPE_STRING, 1))
        return fmi3Error;
    for (k = 0; k < nValueReferences; k++) {
        const char *var = VARIABLES[valueReferences[k]].name;
        if (!values[k]) {
            LOG_ERR(inst, "fmi3SetString: NULL value for %s", var);
            return fmi3Error;
        }
        for (len = 0; len < STRING_MAX && values[k][len]; len++) {}
        if (len >= STRING_MAX) {
            LOG_ERR(inst, "fmi3SetString: value for %s is longer than %d characters", var,
                STRING_MAX - 1);
            return fmi3Error;
        }
    }
    for (k = 0; k < nValueReferences; k++)
        set_text(inst->v.s[VARIABLES[valueReferences[k]].slot], values[k]);
    return fmi3OK;
}

/* ---- types the models do not have: every value reference is of another type ---- */

static fmi3Status no_such_type(fmi3Instance instance, const char *fn, size_t nvr) {
    Instance *inst = (Instance *)instance;
    if (nvr == 0) return fmi3OK;
    if (inst) LOG_ERR(inst, "%s: %s has no variables of this type", fn, MODEL_IDENTIFIER_STRING);
    return fmi3Error;
}

#define NO_SUCH_TYPE(T, CT)                                                                 \
    fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                          size_t nValueReferences, CT values[], size_t nValues) {           \
        (void)valueReferences; (void)values; (void)nValues;                                 \
        return no_such_type(instance, "fmi3Get" #T, nValueReferences);                      \
    }                                                                                       \
    fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                          size_t nValueReferences, const CT values[], size_t nValues) {     \
        (void)valueReferences; (void)values; (void)nValues;                                 \
        return no_such_type(instance, "fmi3Set" #T, nValueReferences);                      \
    }

NO_SUCH_TYPE(Float32, fmi3Float32)
NO_SUCH_TYPE(Int8, fmi3Int8)
NO_SUCH_TYPE(UInt8, fmi3UInt8)
NO_SUCH_TYPE(Int16, fmi3Int16)
NO_SUCH_TYPE(UInt16, fmi3UInt16)
NO_SUCH_TYPE(UInt32, fmi3UInt32)
NO_SUCH_TYPE(Int64, fmi3Int64)
NO_SUCH_TYPE(UInt64, fmi3UInt64)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) {
    (void)valueReferences; (void)valueSizes; (void)values; (void)nValues;
    return no_such_type(instance, "fmi3GetBinary", nValueReferences);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueReferences; (void)valueSizes; (void)values; (void)nValues;
    return no_such_type(instance, "fmi3SetBinary", nValueReferences);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    (void)valueReferences; (void)values;
    return no_such_type(instance, "fmi3GetClock", nValueReferences);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    (void)valueReferences; (void)values;
    return no_such_type(instance, "fmi3SetClock", nValueReferences);
}

/* ---- FMU states ---- */

static size_t saved_size(void) { return sizeof(SavedState) + MODEL_STATE_SIZE; }

static void save(const Instance *inst, SavedState *s) {
    s->magic = STATE_MAGIC;
    s->phase = inst->phase;
    s->start_time = inst->start_time;
    s->time = inst->time;
    memcpy(&s->v, &inst->v, sizeof s->v);
    memcpy(s->state, inst->state, MODEL_STATE_SIZE);
}

static SavedState *ours(Instance *inst, const char *fn, fmi3FMUState p) {
    SavedState *s = (SavedState *)p;
    if (!s || s->magic != STATE_MAGIC) {
        LOG_ERR(inst, "%s: not an FMU state of %s", fn, MODEL_IDENTIFIER_STRING);
        return NULL;
    }
    return s;
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    Instance *inst = check_phase(instance, "fmi3GetFMUState", NOT_ERROR);
    SavedState *s;
    if (!inst) return fmi3Error;
    if (!FMUState) {
        LOG_ERR(inst, "fmi3GetFMUState: NULL FMUState pointer");
        return fmi3Error;
    }
    if (*FMUState) {            /* an earlier state of ours, to be overwritten */
        if (!(s = ours(inst, "fmi3GetFMUState", *FMUState))) return fmi3Error;
    } else if (!(s = (SavedState *)calloc(1, saved_size()))) {
        LOG_ERR(inst, "fmi3GetFMUState: out of memory");
        return fmi3Error;
    }
    save(inst, s);
    *FMUState = s;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    Instance *inst = check_phase(instance, "fmi3SetFMUState", NOT_ERROR);
    SavedState *s;
    if (!inst || !(s = ours(inst, "fmi3SetFMUState", FMUState))) return fmi3Error;
    inst->phase = s->phase;
    inst->start_time = s->start_time;
    inst->time = s->time;
    memcpy(&inst->v, &s->v, sizeof inst->v);
    memcpy(inst->state, s->state, MODEL_STATE_SIZE);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    Instance *inst = (Instance *)instance;
    if (!inst) return fmi3Error;
    if (!FMUState || !*FMUState) return fmi3OK;
    if (!ours(inst, "fmi3FreeFMUState", *FMUState)) return fmi3Error;
    ((SavedState *)*FMUState)->magic = 0;
    free(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

/* Serialized form (native byte order, for the same binary only): "FMI3GLU\0", unsigned
 * format, strlen(token), N_VARIABLES, N_STRINGS, STRING_MAX, sizeof(Values),
 * MODEL_STATE_SIZE; the token's bytes; int phase, double start_time, double time, Values,
 * the model's state block. */
static const char SER_MAGIC[8] = "FMI3GLU";
#define SER_FORMAT 1u
#define SER_WORDS 7

static void ser_words(unsigned w[SER_WORDS]) {
    w[0] = SER_FORMAT;
    w[1] = (unsigned)strlen(MODEL_GUID);
    w[2] = N_VARIABLES;
    w[3] = N_STRINGS;
    w[4] = STRING_MAX;
    w[5] = (unsigned)sizeof(Values);
    w[6] = (unsigned)MODEL_STATE_SIZE;
}

static size_t ser_size(void) {
    return sizeof SER_MAGIC + SER_WORDS * sizeof(unsigned) + strlen(MODEL_GUID) + sizeof(int) +
           2 * sizeof(double) + sizeof(Values) + MODEL_STATE_SIZE;
}

static unsigned char *write_bytes(unsigned char *p, const void *src, size_t n) {
    memcpy(p, src, n);
    return p + n;
}

static const unsigned char *read_bytes(const unsigned char *p, void *dst, size_t n) {
    memcpy(dst, p, n);
    return p + n;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    Instance *inst = check_phase(instance, "fmi3SerializedFMUStateSize", NOT_ERROR);
    if (!inst || !ours(inst, "fmi3SerializedFMUStateSize", FMUState)) return fmi3Error;
    if (!size) {
        LOG_ERR(inst, "fmi3SerializedFMUStateSize: NULL size pointer");
        return fmi3Error;
    }
    *size = ser_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    Instance *inst = check_phase(instance, "fmi3SerializeFMUState", NOT_ERROR);
    SavedState *s;
    unsigned w[SER_WORDS];
    unsigned char *p = (unsigned char *)serializedState;
    int phase;
    if (!inst || !(s = ours(inst, "fmi3SerializeFMUState", FMUState))) return fmi3Error;
    if (!serializedState || size < ser_size()) {
        LOG_ERR(inst, "fmi3SerializeFMUState: buffer of %lu bytes, %lu needed",
            (unsigned long)size, (unsigned long)ser_size());
        return fmi3Error;
    }
    ser_words(w);
    p = write_bytes(p, SER_MAGIC, sizeof SER_MAGIC);
    p = write_bytes(p, w, sizeof w);
    p = write_bytes(p, MODEL_GUID, strlen(MODEL_GUID));
    phase = (int)s->phase;
    p = write_bytes(p, &phase, sizeof phase);
    p = write_bytes(p, &s->start_time, sizeof(double));
    p = write_bytes(p, &s->time, sizeof(double));
    p = write_bytes(p, &s->v, sizeof(Values));
    write_bytes(p, s->state, MODEL_STATE_SIZE);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    static const char *const WORD[SER_WORDS] = {
        "format version", "token length", "N_VARIABLES", "N_STRINGS", "STRING_MAX",
        "sizeof(Values)", "MODEL_STATE_SIZE"};
    Instance *inst = check_phase(instance, "fmi3DeserializeFMUState", NOT_ERROR);
    const unsigned char *p = (const unsigned char *)serializedState;
    unsigned w[SER_WORDS];
    SavedState *s;
    int k, phase;
    if (!inst) return fmi3Error;
    if (!FMUState || !serializedState) {
        LOG_ERR(inst, "fmi3DeserializeFMUState: NULL argument");
        return fmi3Error;
    }
    if (size < sizeof SER_MAGIC || memcmp(p, SER_MAGIC, sizeof SER_MAGIC) != 0) {
        LOG_ERR(inst, "fmi3DeserializeFMUState: not a serialized FMU state of this glue");
        return fmi3Error;
    }
    if (size != ser_size()) {
        LOG_ERR(inst, "fmi3DeserializeFMUState: %lu bytes, %s expects %lu", (unsigned long)size,
            MODEL_IDENTIFIER_STRING, (unsigned long)ser_size());
        return fmi3Error;
    }
    p += sizeof SER_MAGIC;
    ser_words(w);
    for (k = 0; k < SER_WORDS; k++) {
        unsigned got;
        p = read_bytes(p, &got, sizeof got);
        if (got != w[k]) {
            LOG_ERR(inst, "fmi3DeserializeFMUState: %s is %u in the state, %u in %s", WORD[k], got,
                w[k], MODEL_IDENTIFIER_STRING);
            return fmi3Error;
        }
    }
    if (memcmp(p, MODEL_GUID, strlen(MODEL_GUID)) != 0) {
        LOG_ERR(inst, "fmi3DeserializeFMUState: the state is of another FMU (token %.*s, "
            "expected %s)", (int)strlen(MODEL_GUID), (const char *)p, MODEL_GUID);
        return fmi3Error;
    }
    p += strlen(MODEL_GUID);
    p = read_bytes(p, &phase, sizeof phase);
    if (phase != P_INSTANTIATED && phase != P_INITIALIZATION && phase != P_STEP &&
        phase != P_TERMINATED) {
        LOG_ERR(inst, "fmi3DeserializeFMUState: invalid phase %d in the state", phase);
        return fmi3Error;
    }
    if (*FMUState) {
        if (!(s = ours(inst, "fmi3DeserializeFMUState", *FMUState))) return fmi3Error;
    } else if (!(s = (SavedState *)calloc(1, saved_size()))) {
        LOG_ERR(inst, "fmi3DeserializeFMUState: out of memory");
        return fmi3Error;
    }
    s->magic = STATE_MAGIC;
    s->phase = (Phase)phase;
    p = read_bytes(p, &s->start_time, sizeof(double));
    p = read_bytes(p, &s->time, sizeof(double));
    p = read_bytes(p, &s->v, sizeof(Values));
    read_bytes(p, s->state, MODEL_STATE_SIZE);
    *FMUState = s;
    return fmi3OK;
}

/* ---- stepping ---- */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *inst = check_phase(instance, "fmi3DoStep", P_STEP);
    double t = currentCommunicationPoint, h = communicationStepSize;
    char msg[MESSAGE_MAX];
    (void)noSetFMUStatePriorToCurrentPoint;
    if (eventHandlingNeeded) *eventHandlingNeeded = false;
    if (terminateSimulation) *terminateSimulation = false;
    if (earlyReturn) *earlyReturn = false;
    if (!inst) return fmi3Error;
    if (lastSuccessfulTime) *lastSuccessfulTime = inst->time;
    if (!isfinite(h) || h <= 0.0 || !isfinite(t)) {
        LOG_ERR(inst, "fmi3DoStep: communication point %g and step size %g: the step size must "
            "be finite and > 0, the point finite", t, h);
        return fmi3Error;
    }
    if (fabs(t - inst->time) > 1e-9 * (fabs(inst->time) > 1.0 ? fabs(inst->time) : 1.0)) {
        LOG_ERR(inst, "fmi3DoStep: communication point %.17g, but the FMU is at t = %.17g", t,
            inst->time);
        return fmi3Error;
    }
    msg[0] = '\0';
    if (model_do_step(&inst->v, inst->state, t, h, msg) != 0)
        return failed(inst, "fmi3DoStep", msg);
    inst->time = t + h;
    if (lastSuccessfulTime) *lastSuccessfulTime = t + h;
    return fmi3OK;
}

/* ---- not supported: logged fmi3Error ---- */

static fmi3Status refuse(fmi3Instance instance, const char *fn, const char *why) {
    Instance *inst = (Instance *)instance;
    if (inst) LOG_ERR(inst, "%s is not supported: %s", fn, why);
    return fmi3Error;
}

#define NO_ME "the FMU is co-simulation only (no ModelExchange element)"
#define NO_SE "the FMU is co-simulation only (no ScheduledExecution element)"
#define NO_EVENTS "hasEventMode is false"
#define NO_CLOCKS "the FMU has no clocks"

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    return refuse(instance, "fmi3EnterEventMode", NO_EVENTS);
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    return refuse(instance, "fmi3EnterStepMode", NO_EVENTS ": the FMU is in step mode after "
                  "fmi3ExitInitializationMode");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return refuse(instance, "fmi3EnterConfigurationMode", "the FMU has no structural "
                  "parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return refuse(instance, "fmi3ExitConfigurationMode", "the FMU has no structural "
                  "parameters");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return refuse(instance, "fmi3EvaluateDiscreteStates", NO_EVENTS);
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    (void)discreteStatesNeedUpdate; (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged; (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined; (void)nextEventTime;
    return refuse(instance, "fmi3UpdateDiscreteStates", NO_EVENTS);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    return refuse(instance, "fmi3GetNumberOfVariableDependencies",
                  "the modelDescription declares no dependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    return refuse(instance, "fmi3GetVariableDependencies",
                  "the modelDescription declares no dependencies");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                        const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return refuse(instance, "fmi3GetDirectionalDerivative",
                  "providesDirectionalDerivatives is false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return refuse(instance, "fmi3GetAdjointDerivative", "providesAdjointDerivatives is false");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    (void)valueReferences; (void)nValueReferences; (void)orders; (void)values; (void)nValues;
    return refuse(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance,
                                  const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals; (void)qualifiers;
    return refuse(instance, "fmi3GetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance,
                                   const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    (void)qualifiers;
    return refuse(instance, "fmi3GetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    return refuse(instance, "fmi3GetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return refuse(instance, "fmi3GetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance,
                                  const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals;
    return refuse(instance, "fmi3SetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance,
                                   const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return refuse(instance, "fmi3SetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    return refuse(instance, "fmi3SetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return refuse(instance, "fmi3SetShiftFraction", NO_CLOCKS);
}

/* Model Exchange */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    return refuse(instance, "fmi3EnterContinuousTimeMode", NO_ME);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return refuse(instance, "fmi3CompletedIntegratorStep", NO_ME);
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    (void)time;
    return refuse(instance, "fmi3SetTime", NO_ME);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    (void)continuousStates; (void)nContinuousStates;
    return refuse(instance, "fmi3SetContinuousStates", NO_ME);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    (void)derivatives; (void)nContinuousStates;
    return refuse(instance, "fmi3GetContinuousStateDerivatives", NO_ME);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    (void)eventIndicators; (void)nEventIndicators;
    return refuse(instance, "fmi3GetEventIndicators", NO_ME);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    (void)continuousStates; (void)nContinuousStates;
    return refuse(instance, "fmi3GetContinuousStates", NO_ME);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    (void)nominals; (void)nContinuousStates;
    return refuse(instance, "fmi3GetNominalsOfContinuousStates", NO_ME);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    (void)nEventIndicators;
    return refuse(instance, "fmi3GetNumberOfEventIndicators", NO_ME);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    (void)nContinuousStates;
    return refuse(instance, "fmi3GetNumberOfContinuousStates", NO_ME);
}

/* Scheduled Execution */

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    return refuse(instance, "fmi3ActivateModelPartition", NO_SE);
}
