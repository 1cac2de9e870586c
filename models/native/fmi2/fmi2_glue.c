/*
 * FMI 2.0 co-simulation glue, compiled together with one model file (see model.h).
 *
 * The glue owns everything FMI: the instance's phase, get/set checks against VARIABLES,
 * logging, FMU states and their serialisation. The model only sees Values and its state
 * block. Every instance is one heap block; the file has no writable globals, so instances
 * are independent and the library may be loaded by several hosts in one process.
 *
 * Errors in the host's use of the API (a wrong value reference, a call in the wrong phase)
 * return fmi2Error and leave the instance as it was; a failure of the model itself
 * (model_initialize, model_do_step) puts the instance into the error phase, from which only
 * getters, fmi2Reset and fmi2FreeInstance are accepted.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

#if defined(__GNUC__)
#define PRINTF_LIKE(f, a) __attribute__((format(printf, f, a)))
#else
#define PRINTF_LIKE(f, a)
#endif

typedef enum {
    PHASE_INSTANTIATED = 1,
    PHASE_INITIALIZATION = 2,
    PHASE_STEP_COMPLETE = 4,
    PHASE_TERMINATED = 8,
    PHASE_ERROR = 16
} Phase;

#define ANY_PHASE 31u
#define USABLE (ANY_PHASE & ~(unsigned)PHASE_ERROR)

typedef struct {
    char *name;
    fmi2CallbackFunctions cb;   /* a copy: the host need not keep its struct alive */
    int debug;                  /* logAll messages on */
    Phase phase;
    double start_time;
    double time;
    Values v;
    void *state;                /* MODEL_STATE_SIZE bytes */
} Instance;

/* fmi2FMUstate: everything that determines the continuation of a run. */
#define SNAPSHOT_MAGIC 0x46324753u
typedef struct {
    unsigned magic;             /* catches a pointer that is not one of ours */
    Phase phase;
    double start_time;
    double time;
    Values v;
    unsigned char state[];      /* MODEL_STATE_SIZE bytes */
} Snapshot;

static const char *const TYPE_NAMES[] = {"Real", "Integer", "Boolean", "String"};

static const char *phase_name(Phase p) {
    switch (p) {
    case PHASE_INSTANTIATED: return "instantiated";
    case PHASE_INITIALIZATION: return "initialization mode";
    case PHASE_STEP_COMPLETE: return "step complete";
    case PHASE_TERMINATED: return "terminated";
    default: return "error";
    }
}

/* ---- memory: the host's allocator if it gave both functions, else the C library ---- */

static void *mem_alloc(const fmi2CallbackFunctions *cb, size_t n) {
    void *p;
    if (n == 0) n = 1;      /* calloc(0) may return NULL, which would look like a failure */
    if (cb && cb->allocateMemory && cb->freeMemory) {
        p = cb->allocateMemory(1, n);
        if (p) memset(p, 0, n);     /* do not rely on the host zeroing */
        return p;
    }
    return calloc(1, n);
}

static void mem_free(const fmi2CallbackFunctions *cb, void *p) {
    if (!p) return;
    if (cb && cb->allocateMemory && cb->freeMemory) cb->freeMemory(p);
    else free(p);
}

/* ---- logging ---- */

static void vlog_to(const fmi2CallbackFunctions *cb, const char *name, fmi2Status status,
                    const char *category, const char *fmt, va_list ap) {
    char text[MESSAGE_MAX + 512];
    char escaped[2 * sizeof text];
    size_t i, k = 0;
    if (!cb || !cb->logger) return;
    vsnprintf(text, sizeof text, fmt, ap);
    text[sizeof text - 1] = '\0';   /* some C libraries do not terminate on truncation */
    /* The logger treats its message as a printf format: double every '%' so a model's
     * message is shown as written, by formatting loggers and plain ones alike. */
    for (i = 0; text[i] && k + 2 < sizeof escaped; i++) {
        if (text[i] == '%') escaped[k++] = '%';
        escaped[k++] = text[i];
    }
    escaped[k] = '\0';
    cb->logger(cb->componentEnvironment, name ? name : "", status, category, escaped);
}

/* An error before there is an instance (fmi2Instantiate). */
static void PRINTF_LIKE(3, 4)
log_early(const fmi2CallbackFunctions *cb, const char *name, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog_to(cb, name, fmi2Error, "logStatusError", fmt, ap);
    va_end(ap);
}

/* Errors and warnings always reach the host; logAll messages only with debug logging on. */
static void PRINTF_LIKE(4, 5)
log_msg(const Instance *inst, fmi2Status status, const char *category, const char *fmt, ...) {
    va_list ap;
    if (status == fmi2OK && !inst->debug) return;
    va_start(ap, fmt);
    vlog_to(&inst->cb, inst->name, status, category, fmt, ap);
    va_end(ap);
}

#define LOG_ERROR(inst, ...) log_msg(inst, fmi2Error, "logStatusError", __VA_ARGS__)
#define LOG_WARNING(inst, ...) log_msg(inst, fmi2Warning, "logStatusWarning", __VA_ARGS__)
#define LOG_DEBUG(inst, ...) log_msg(inst, fmi2OK, "logAll", __VA_ARGS__)

/* The instance if c is one and fn is allowed in its phase (a mask of Phase bits). */
static Instance *enter(fmi2Component c, const char *fn, unsigned allowed) {
    Instance *inst = (Instance *)c;
    if (!inst) return NULL;
    if (!((unsigned)inst->phase & allowed)) {
        LOG_ERROR(inst, "%s is not allowed in phase '%s'", fn, phase_name(inst->phase));
        return NULL;
    }
    return inst;
}

/* ---- values ---- */

static void copy_string(char *dst, const char *src) {
    size_t n = src ? strlen(src) : 0;
    if (n > STRING_MAX - 1) n = STRING_MAX - 1;
    if (n) memcpy(dst, src, n);
    dst[n] = '\0';
}

static void reset_values(Instance *inst) {
    int vr;
    memset(&inst->v, 0, sizeof inst->v);
    for (vr = 0; vr < N_VARIABLES; vr++) {
        const VariableInfo *var = &VARIABLES[vr];
        if (var->type == TYPE_REAL) inst->v.r[vr] = var->start_real;
        else if (var->type == TYPE_STRING) copy_string(inst->v.s[var->slot], var->start_string);
        else inst->v.i[vr] = var->start_int;
    }
    memset(inst->state, 0, MODEL_STATE_SIZE);
    inst->start_time = 0.0;
    inst->time = 0.0;
    inst->phase = PHASE_INSTANTIATED;
}

/* A variable table that does not fit Values is a build error: refuse to instantiate. */
static int check_table(const fmi2CallbackFunctions *cb, const char *name) {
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
            log_early(cb, name, "%s: variable table: %s (vr %d) %s", MODEL_IDENTIFIER_STRING,
                      var->name, vr, bad);
            return 0;
        }
    }
    return 1;
}

/* Checks that vr[0..nvr) exist, have the function's type and, when setting, may be set
 * now. All are checked before any value is written, so a refused call changes nothing. */
static int check_refs(Instance *inst, const char *fn, const fmi2ValueReference vr[],
                      size_t nvr, const void *values, int type, int setting) {
    size_t k;
    if (nvr == 0) return 1;
    if (!vr || !values) {
        LOG_ERROR(inst, "%s: NULL value reference or value array with nvr = %lu", fn,
                  (unsigned long)nvr);
        return 0;
    }
    for (k = 0; k < nvr; k++) {
        const VariableInfo *var;
        if (vr[k] >= (fmi2ValueReference)N_VARIABLES) {
            LOG_ERROR(inst, "%s: value reference %u does not exist (%s has %d variables)", fn,
                      vr[k], MODEL_IDENTIFIER_STRING, N_VARIABLES);
            return 0;
        }
        var = &VARIABLES[vr[k]];
        if (var->type != type) {
            LOG_ERROR(inst, "%s: variable %s (vr %u) is of type %s, not %s", fn, var->name,
                      vr[k], TYPE_NAMES[var->type], TYPE_NAMES[type]);
            return 0;
        }
        if (!setting) continue;
        if (var->causality == CAUSALITY_OUTPUT) {
            LOG_ERROR(inst, "%s: variable %s (vr %u) is an output and cannot be set", fn,
                      var->name, vr[k]);
            return 0;
        }
        if (var->causality == CAUSALITY_PARAMETER &&
            !(inst->phase & (PHASE_INSTANTIATED | PHASE_INITIALIZATION))) {
            LOG_ERROR(inst, "%s: parameter %s (vr %u) is fixed: it can only be set before "
                      "fmi2ExitInitializationMode (phase is '%s')", fn, var->name, vr[k],
                      phase_name(inst->phase));
            return 0;
        }
    }
    return 1;
}

#define SETTABLE (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP_COMPLETE)

/* ---- common functions ---- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Instance *inst = enter(c, "fmi2SetDebugLogging", ANY_PHASE);
    size_t k;
    int all = nCategories == 0;     /* no list: every category */
    fmi2Status status = fmi2OK;
    if (!inst) return fmi2Error;
    if (nCategories > 0 && !categories) {
        LOG_ERROR(inst, "fmi2SetDebugLogging: NULL categories with nCategories = %lu",
                  (unsigned long)nCategories);
        return fmi2Error;
    }
    for (k = 0; k < nCategories; k++) {
        const char *cat = categories[k] ? categories[k] : "(null)";
        if (strcmp(cat, "logAll") == 0) all = 1;
        else if (strcmp(cat, "logStatusWarning") != 0 && strcmp(cat, "logStatusError") != 0) {
            /* a harmless host mistake: the known categories still take effect */
            LOG_WARNING(inst, "fmi2SetDebugLogging: unknown log category '%s' ignored", cat);
            status = fmi2Warning;
        }
    }
    /* warnings and errors are always reported; the switch concerns logAll */
    inst->debug = loggingOn && all;
    return status;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    const char *name = instanceName ? instanceName : "";
    Instance *inst;
    (void)fmuResourceLocation;      /* the models need no resources */
    (void)visible;
    if (fmuType != fmi2CoSimulation) {
        log_early(functions, name, "%s supports co-simulation only, not model exchange",
                  MODEL_IDENTIFIER_STRING);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        log_early(functions, name, "%s: wrong GUID %s (this binary is %s)",
                  MODEL_IDENTIFIER_STRING, fmuGUID ? fmuGUID : "(null)", MODEL_GUID);
        return NULL;
    }
    if (!check_table(functions, name)) return NULL;
    inst = (Instance *)mem_alloc(functions, sizeof *inst);
    if (!inst) return NULL;
    if (functions) inst->cb = *functions;
    inst->name = (char *)mem_alloc(functions, strlen(name) + 1);
    inst->state = mem_alloc(functions, MODEL_STATE_SIZE);
    if (!inst->name || !inst->state) {
        log_early(functions, name, "%s: out of memory", MODEL_IDENTIFIER_STRING);
        mem_free(functions, inst->name);
        mem_free(functions, inst->state);
        mem_free(functions, inst);
        return NULL;
    }
    memcpy(inst->name, name, strlen(name) + 1);
    inst->debug = loggingOn != fmi2False;
    reset_values(inst);
    LOG_DEBUG(inst, "fmi2Instantiate: %s, GUID %s", MODEL_IDENTIFIER_STRING, MODEL_GUID);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    fmi2CallbackFunctions cb;
    if (!inst) return;
    cb = inst->cb;      /* the instance holding it is freed last */
    mem_free(&cb, inst->state);
    mem_free(&cb, inst->name);
    mem_free(&cb, inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = enter(c, "fmi2SetupExperiment", PHASE_INSTANTIATED);
    (void)toleranceDefined;     /* fixed-step models: no tolerance, no stop time to honour */
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!inst) return fmi2Error;
    if (!isfinite(startTime)) {
        LOG_ERROR(inst, "fmi2SetupExperiment: startTime = %g is not finite", startTime);
        return fmi2Error;
    }
    inst->start_time = startTime;
    inst->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = enter(c, "fmi2EnterInitializationMode", PHASE_INSTANTIATED);
    if (!inst) return fmi2Error;
    inst->phase = PHASE_INITIALIZATION;
    return fmi2OK;
}

/* A model failure: report the model's message and refuse all but getters and Reset. */
static fmi2Status model_failed(Instance *inst, const char *fn, char *msg) {
    msg[MESSAGE_MAX - 1] = '\0';
    LOG_ERROR(inst, "%s", msg[0] ? msg : "the model failed without a message");
    LOG_DEBUG(inst, "%s failed; the instance accepts only getters, fmi2Reset and "
              "fmi2FreeInstance now", fn);
    inst->phase = PHASE_ERROR;
    return fmi2Error;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = enter(c, "fmi2ExitInitializationMode", PHASE_INITIALIZATION);
    char msg[MESSAGE_MAX];
    if (!inst) return fmi2Error;
    msg[0] = '\0';
    if (model_initialize(&inst->v, inst->state, msg) != 0)
        return model_failed(inst, "fmi2ExitInitializationMode", msg);
    inst->time = inst->start_time;
    inst->phase = PHASE_STEP_COMPLETE;
    LOG_DEBUG(inst, "fmi2ExitInitializationMode: initialized at t = %.17g", inst->time);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *inst = enter(c, "fmi2Terminate", PHASE_STEP_COMPLETE);
    if (!inst) return fmi2Error;
    inst->phase = PHASE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = enter(c, "fmi2Reset", ANY_PHASE);
    if (!inst) return fmi2Error;
    reset_values(inst);
    LOG_DEBUG(inst, "fmi2Reset: start values restored");
    return fmi2OK;
}

/* ---- getting and setting values ---- */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Instance *inst = enter(c, "fmi2GetReal", ANY_PHASE);
    size_t k;
    if (!inst || !check_refs(inst, "fmi2GetReal", vr, nvr, value, TYPE_REAL, 0))
        return fmi2Error;
    for (k = 0; k < nvr; k++) value[k] = inst->v.r[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    Instance *inst = enter(c, "fmi2GetInteger", ANY_PHASE);
    size_t k;
    if (!inst || !check_refs(inst, "fmi2GetInteger", vr, nvr, value, TYPE_INTEGER, 0))
        return fmi2Error;
    for (k = 0; k < nvr; k++) value[k] = inst->v.i[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    Instance *inst = enter(c, "fmi2GetBoolean", ANY_PHASE);
    size_t k;
    if (!inst || !check_refs(inst, "fmi2GetBoolean", vr, nvr, value, TYPE_BOOLEAN, 0))
        return fmi2Error;
    for (k = 0; k < nvr; k++) value[k] = inst->v.i[vr[k]] ? fmi2True : fmi2False;
    return fmi2OK;
}

/* The pointers stay valid until the next call that changes the instance (FMI 2 rule). */
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    Instance *inst = enter(c, "fmi2GetString", ANY_PHASE);
    size_t k;
    if (!inst || !check_refs(inst, "fmi2GetString", vr, nvr, value, TYPE_STRING, 0))
        return fmi2Error;
    for (k = 0; k < nvr; k++) value[k] = inst->v.s[VARIABLES[vr[k]].slot];
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Instance *inst = enter(c, "fmi2SetReal", SETTABLE);
    size_t k;
    if (!inst || !check_refs(inst, "fmi2SetReal", vr, nvr, value, TYPE_REAL, 1))
        return fmi2Error;
    for (k = 0; k < nvr; k++) inst->v.r[vr[k]] = value[k];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    Instance *inst = enter(c, "fmi2SetInteger", SETTABLE);
    size_t k;
    if (!inst || !check_refs(inst, "fmi2SetInteger", vr, nvr, value, TYPE_INTEGER, 1))
        return fmi2Error;
    for (k = 0; k < nvr; k++) inst->v.i[vr[k]] = value[k];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    Instance *inst = enter(c, "fmi2SetBoolean", SETTABLE);
    size_t k;
    if (!inst || !check_refs(inst, "fmi2SetBoolean", vr, nvr, value, TYPE_BOOLEAN, 1))
        return fmi2Error;
    for (k = 0; k < nvr; k++) inst->v.i[vr[k]] = value[k] != fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    Instance *inst = enter(c, "fmi2SetString", SETTABLE);
    size_t k, len;
    if (!inst || !check_refs(inst, "fmi2SetString", vr, nvr, value, TYPE_STRING, 1))
        return fmi2Error;
    for (k = 0; k < nvr; k++) {
        const char *var = VARIABLES[vr[k]].name;
        if (!value[k]) {
            LOG_ERROR(inst, "fmi2SetString: NULL value for %s", var);
            return fmi2Error;
        }
        for (len = 0; len < STRING_MAX && value[k][len]; len++) {}  /* bounded strlen */
        if (len >= STRING_MAX) {
            LOG_ERROR(inst, "fmi2SetString: value for %s is longer than %d characters", var,
                      STRING_MAX - 1);
            return fmi2Error;
        }
    }
    for (k = 0; k < nvr; k++) copy_string(inst->v.s[VARIABLES[vr[k]].slot], value[k]);
    return fmi2OK;
}

/* ---- FMU states ---- */

static size_t snapshot_size(void) { return sizeof(Snapshot) + MODEL_STATE_SIZE; }

static void take_snapshot(const Instance *inst, Snapshot *s) {
    s->magic = SNAPSHOT_MAGIC;
    s->phase = inst->phase;
    s->start_time = inst->start_time;
    s->time = inst->time;
    memcpy(&s->v, &inst->v, sizeof s->v);
    memcpy(s->state, inst->state, MODEL_STATE_SIZE);
}

static Snapshot *as_snapshot(Instance *inst, const char *fn, fmi2FMUstate FMUstate) {
    Snapshot *s = (Snapshot *)FMUstate;
    if (!s || s->magic != SNAPSHOT_MAGIC) {
        LOG_ERROR(inst, "%s: not an FMU state of %s", fn, MODEL_IDENTIFIER_STRING);
        return NULL;
    }
    return s;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *inst = enter(c, "fmi2GetFMUstate", USABLE);
    Snapshot *s;
    if (!inst) return fmi2Error;
    if (!FMUstate) {
        LOG_ERROR(inst, "fmi2GetFMUstate: NULL FMUstate pointer");
        return fmi2Error;
    }
    /* a non-NULL *FMUstate is an earlier state of ours to overwrite (FMI 2 rule) */
    if (*FMUstate) {
        if (!(s = as_snapshot(inst, "fmi2GetFMUstate", *FMUstate))) return fmi2Error;
    } else if (!(s = (Snapshot *)mem_alloc(&inst->cb, snapshot_size()))) {
        LOG_ERROR(inst, "fmi2GetFMUstate: out of memory");
        return fmi2Error;
    }
    take_snapshot(inst, s);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    Instance *inst = enter(c, "fmi2SetFMUstate", USABLE);
    Snapshot *s;
    if (!inst || !(s = as_snapshot(inst, "fmi2SetFMUstate", FMUstate))) return fmi2Error;
    inst->phase = s->phase;
    inst->start_time = s->start_time;
    inst->time = s->time;
    memcpy(&inst->v, &s->v, sizeof inst->v);
    memcpy(inst->state, s->state, MODEL_STATE_SIZE);
    return fmi2OK;
}

/* Allowed in every phase: a host must be able to release what it holds. */
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    if (!inst) return fmi2Error;
    if (!FMUstate || !*FMUstate) return fmi2OK;
    if (!as_snapshot(inst, "fmi2FreeFMUstate", *FMUstate)) return fmi2Error;
    ((Snapshot *)*FMUstate)->magic = 0;     /* a second free or use is then caught */
    mem_free(&inst->cb, *FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

/* Serialized layout (native byte order: a blob is for the same binary only):
 *   magic[8] "FMI2GLU", then as unsigned: format, strlen(GUID), N_VARIABLES, N_STRINGS,
 *   STRING_MAX, sizeof(Values), MODEL_STATE_SIZE; the GUID's bytes; then int phase,
 *   double start_time, double time, Values, the state block. */
static const char BLOB_MAGIC[8] = "FMI2GLU";
#define BLOB_FORMAT 1u
#define BLOB_WORDS 7

static void blob_header(unsigned words[BLOB_WORDS]) {
    words[0] = BLOB_FORMAT;
    words[1] = (unsigned)strlen(MODEL_GUID);
    words[2] = N_VARIABLES;
    words[3] = N_STRINGS;
    words[4] = STRING_MAX;
    words[5] = (unsigned)sizeof(Values);
    words[6] = (unsigned)MODEL_STATE_SIZE;
}

static size_t blob_size(void) {
    return sizeof BLOB_MAGIC + sizeof(unsigned) * BLOB_WORDS + strlen(MODEL_GUID) +
           sizeof(int) + 2 * sizeof(double) + sizeof(Values) + MODEL_STATE_SIZE;
}

static unsigned char *put(unsigned char *p, const void *src, size_t n) {
    memcpy(p, src, n);
    return p + n;
}

static const unsigned char *get(const unsigned char *p, void *dst, size_t n) {
    memcpy(dst, p, n);
    return p + n;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    Instance *inst = enter(c, "fmi2SerializedFMUstateSize", USABLE);
    if (!inst || !as_snapshot(inst, "fmi2SerializedFMUstateSize", FMUstate)) return fmi2Error;
    if (!size) {
        LOG_ERROR(inst, "fmi2SerializedFMUstateSize: NULL size pointer");
        return fmi2Error;
    }
    *size = blob_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    Instance *inst = enter(c, "fmi2SerializeFMUstate", USABLE);
    Snapshot *s;
    unsigned words[BLOB_WORDS];
    unsigned char *p = (unsigned char *)serializedState;
    int phase;
    if (!inst || !(s = as_snapshot(inst, "fmi2SerializeFMUstate", FMUstate))) return fmi2Error;
    if (!serializedState || size < blob_size()) {
        LOG_ERROR(inst, "fmi2SerializeFMUstate: buffer of %lu bytes, %lu needed",
                  (unsigned long)size, (unsigned long)blob_size());
        return fmi2Error;
    }
    blob_header(words);
    p = put(p, BLOB_MAGIC, sizeof BLOB_MAGIC);
    p = put(p, words, sizeof words);
    p = put(p, MODEL_GUID, strlen(MODEL_GUID));
    phase = (int)s->phase;
    p = put(p, &phase, sizeof phase);
    p = put(p, &s->start_time, sizeof(double));
    p = put(p, &s->time, sizeof(double));
    p = put(p, &s->v, sizeof(Values));
    put(p, s->state, MODEL_STATE_SIZE);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    static const char *const WORD_NAMES[BLOB_WORDS] = {
        "format version", "GUID length", "N_VARIABLES", "N_STRINGS", "STRING_MAX",
        "sizeof(Values)", "MODEL_STATE_SIZE"};
    Instance *inst = enter(c, "fmi2DeSerializeFMUstate", USABLE);
    const unsigned char *p = (const unsigned char *)serializedState;
    unsigned words[BLOB_WORDS];
    Snapshot *s;
    int k, phase;
    if (!inst) return fmi2Error;
    if (!FMUstate || !serializedState) {
        LOG_ERROR(inst, "fmi2DeSerializeFMUstate: NULL argument");
        return fmi2Error;
    }
    if (size < sizeof BLOB_MAGIC || memcmp(p, BLOB_MAGIC, sizeof BLOB_MAGIC) != 0) {
        LOG_ERROR(inst, "fmi2DeSerializeFMUstate: not a serialized FMU state of this glue");
        return fmi2Error;
    }
    if (size != blob_size()) {
        LOG_ERROR(inst, "fmi2DeSerializeFMUstate: %lu bytes, %s expects %lu",
                  (unsigned long)size, MODEL_IDENTIFIER_STRING, (unsigned long)blob_size());
        return fmi2Error;
    }
    p += sizeof BLOB_MAGIC;
    blob_header(words);
    for (k = 0; k < BLOB_WORDS; k++) {
        unsigned w;
        p = get(p, &w, sizeof w);
        if (w != words[k]) {
            LOG_ERROR(inst, "fmi2DeSerializeFMUstate: %s is %u in the state, %u in %s",
                      WORD_NAMES[k], w, words[k], MODEL_IDENTIFIER_STRING);
            return fmi2Error;
        }
    }
    if (memcmp(p, MODEL_GUID, strlen(MODEL_GUID)) != 0) {
        LOG_ERROR(inst, "fmi2DeSerializeFMUstate: the state is of another FMU (GUID %.*s, "
                  "expected %s)", (int)strlen(MODEL_GUID), (const char *)p, MODEL_GUID);
        return fmi2Error;
    }
    p += strlen(MODEL_GUID);
    p = get(p, &phase, sizeof phase);
    if (phase != PHASE_INSTANTIATED && phase != PHASE_INITIALIZATION &&
        phase != PHASE_STEP_COMPLETE && phase != PHASE_TERMINATED) {
        LOG_ERROR(inst, "fmi2DeSerializeFMUstate: invalid phase %d in the state", phase);
        return fmi2Error;
    }
    /* reuse the host's state if it passes one (as for fmi2GetFMUstate) */
    if (*FMUstate) {
        if (!(s = as_snapshot(inst, "fmi2DeSerializeFMUstate", *FMUstate))) return fmi2Error;
    } else if (!(s = (Snapshot *)mem_alloc(&inst->cb, snapshot_size()))) {
        LOG_ERROR(inst, "fmi2DeSerializeFMUstate: out of memory");
        return fmi2Error;
    }
    s->magic = SNAPSHOT_MAGIC;
    s->phase = (Phase)phase;
    p = get(p, &s->start_time, sizeof(double));
    p = get(p, &s->time, sizeof(double));
    p = get(p, &s->v, sizeof(Values));
    get(p, s->state, MODEL_STATE_SIZE);
    *FMUstate = s;
    return fmi2OK;
}

/* ---- not supported ---- */

static fmi2Status unsupported(fmi2Component c, const char *fn, const char *why) {
    Instance *inst = (Instance *)c;
    if (inst) LOG_ERROR(inst, "%s is not supported: %s", fn, why);
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown;
    (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative",
                       "providesDirectionalDerivative is false");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return unsupported(c, "fmi2CancelStep", "fmi2DoStep never runs asynchronously");
}

/* ---- stepping ---- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = enter(c, "fmi2DoStep", PHASE_STEP_COMPLETE);
    double t = currentCommunicationPoint, h = communicationStepSize;
    char msg[MESSAGE_MAX];
    (void)noSetFMUStatePriorToCurrentPoint;     /* states are kept by the host, not by us */
    if (!inst) return fmi2Error;
    if (!isfinite(h) || h <= 0.0 || !isfinite(t)) {
        LOG_ERROR(inst, "fmi2DoStep: communication point %g and step size %g: the step size "
                  "must be finite and > 0, the point finite", t, h);
        return fmi2Error;
    }
    /* the host's grid may differ from our sum of steps by rounding, not by a step */
    if (fabs(t - inst->time) > 1e-9 * (fabs(inst->time) > 1.0 ? fabs(inst->time) : 1.0)) {
        LOG_ERROR(inst, "fmi2DoStep: communication point %.17g, but the FMU is at t = %.17g",
                  t, inst->time);
        return fmi2Error;
    }
    msg[0] = '\0';
    if (model_do_step(&inst->v, inst->state, t, h, msg) != 0)
        return model_failed(inst, "fmi2DoStep", msg);
    inst->time = t + h;
    return fmi2OK;
}

/* ---- status: steps are synchronous and never end the simulation early ---- */

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    Instance *inst = enter(c, "fmi2GetStatus", ANY_PHASE);
    (void)s;
    (void)value;
    if (!inst) return fmi2Error;
    LOG_DEBUG(inst, "fmi2GetStatus: no asynchronous step, nothing to report");
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *inst = enter(c, "fmi2GetRealStatus", ANY_PHASE);
    if (!inst) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    if (!value) {
        LOG_ERROR(inst, "fmi2GetRealStatus: NULL value pointer");
        return fmi2Error;
    }
    *value = inst->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    Instance *inst = enter(c, "fmi2GetIntegerStatus", ANY_PHASE);
    (void)s;
    (void)value;
    return inst ? fmi2Discard : fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *inst = enter(c, "fmi2GetBooleanStatus", ANY_PHASE);
    if (!inst) return fmi2Error;
    if (s != fmi2Terminated) return fmi2Discard;
    if (!value) {
        LOG_ERROR(inst, "fmi2GetBooleanStatus: NULL value pointer");
        return fmi2Error;
    }
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    Instance *inst = enter(c, "fmi2GetStringStatus", ANY_PHASE);
    (void)s;
    (void)value;
    return inst ? fmi2Discard : fmi2Error;
}
