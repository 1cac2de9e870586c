/*
 * The FMI glue's core (see core.h), compiled with one model file. Every instance is one heap
 * block and the file has no writable globals, so instances are independent and a library
 * may be loaded by several hosts in one process.
 *
 * Errors in the host's use of the API (a wrong value reference, a call in the wrong phase)
 * return GLUE_ERROR and leave the instance as it was; a failure of the model itself
 * (model_initialize, model_do_step) puts the instance into the error phase, from which only
 * getters, reset and freeing are accepted.
 */
#include "core.h"

#if defined(ME_STATES)      /* a Model Exchange FMU: outputs follow inputs set (me/me_core.c) */
#include "me_core.h"
#define ME_INPUTS_SET(inst) ((inst)->phase == PHASE_STEP ? me_outputs_stale(inst) : (void)0)
#define ME_FRESH_OUTPUTS(inst) me_refresh_outputs(inst)
#else
#define ME_INPUTS_SET(inst) ((void)0)
#define ME_FRESH_OUTPUTS(inst) ((void)0)
#endif

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* access[] bits of a value reference: its type (gettable as that type) and the phases in
 * which it may be set (parameters before the end of initialisation, inputs always) */
#define ACCESS_TYPE(type) (1u << (type))
#define SET_BEFORE_STEP 16u
#define SET_IN_STEP 32u

#if defined(__GNUC__)
#define COLD __attribute__((cold, noinline))
#else
#define COLD
#endif

static const char *phase_name(const Instance *inst) {
    unsigned bit;
    for (bit = 0; bit < 5; bit++)
        if ((unsigned)inst->phase == 1u << bit) return inst->fmi->phase_names[bit];
    return "error";
}

/* ---- memory: the host's allocator if it gave both functions, else the C library ---- */

static void *mem_alloc(const GlueHost *host, size_t n) {
    void *p;
    if (n == 0) n = 1;      /* calloc(0) may return NULL, which would look like a failure */
    if (host->allocate && host->release) {
        p = host->allocate(1, n);
        if (p) memset(p, 0, n);     /* do not rely on the host zeroing */
        return p;
    }
    return calloc(1, n);
}

static void mem_free(const GlueHost *host, void *p) {
    if (!p) return;
    if (host->allocate && host->release) host->release(p);
    else free(p);
}

/* ---- logging ---- */

static void vlog_to(const GlueVersion *fmi, const GlueHost *host, const char *name,
                    GlueStatus status, const char *category, const char *fmt, va_list ap) {
    char text[MESSAGE_MAX + 512];
    if (!host->logger) return;
    vsnprintf(text, sizeof text, fmt, ap);
    text[sizeof text - 1] = '\0';   /* some C libraries do not terminate on truncation */
    fmi->send(host, name ? name : "", status, category, text);
}

void glue_log_early(const GlueVersion *fmi, const GlueHost *host, const char *name,
                    const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog_to(fmi, host, name, GLUE_ERROR, "logStatusError", fmt, ap);
    va_end(ap);
}

void glue_log(const Instance *inst, GlueStatus status, const char *category, const char *fmt,
              ...) {
    va_list ap;
    if (status == GLUE_OK && !inst->debug) return;
    va_start(ap, fmt);
    vlog_to(inst->fmi, &inst->host, inst->name, status, category, fmt, ap);
    va_end(ap);
}

Instance *glue_enter(void *c, const char *fn, unsigned allowed) {
    Instance *inst = (Instance *)c;
    if (!inst) return NULL;
    if (!((unsigned)inst->phase & allowed)) {
        LOG_ERROR(inst, "%s is not allowed in phase '%s'", fn, phase_name(inst));
        return NULL;
    }
    return inst;
}

/* ---- the instance ---- */

static void copy_string(char *dst, const char *src) {
    size_t n = src ? strlen(src) : 0;
    if (n > STRING_MAX - 1) n = STRING_MAX - 1;
    if (n) memcpy(dst, src, n);
    dst[n] = '\0';
}

static void start_values(Instance *inst) {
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
static int check_table(const GlueVersion *fmi, const GlueHost *host, const char *name) {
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
            glue_log_early(fmi, host, name, "%s: variable table: %s (vr %d) %s",
                           MODEL_IDENTIFIER_STRING, var->name, vr, bad);
            return 0;
        }
    }
    return 1;
}

static void build_access(Instance *inst) {
    int vr;
    for (vr = 0; vr < N_VARIABLES; vr++) {
        const VariableInfo *var = &VARIABLES[vr];
        unsigned a = ACCESS_TYPE(var->type);
        if (var->causality == CAUSALITY_PARAMETER) a |= SET_BEFORE_STEP;
        if (var->causality == CAUSALITY_INPUT) a |= SET_BEFORE_STEP | SET_IN_STEP;
        inst->access[vr] = (unsigned char)a;
    }
    inst->access[TIME_VR] = inst->fmi->has_time_variable ? ACCESS_TYPE(TYPE_REAL) : 0u;
}

Instance *glue_instantiate(const GlueVersion *fmi, const GlueHost *host, const char *name,
                           int logging_on) {
    Instance *inst;
    size_t len = strlen(name);
    if (!check_table(fmi, host, name)) return NULL;
    inst = (Instance *)mem_alloc(host, sizeof *inst);
    if (!inst) return NULL;
    inst->fmi = fmi;
    inst->host = *host;
    inst->name = (char *)mem_alloc(host, len + 1);
    inst->state = mem_alloc(host, MODEL_STATE_SIZE);
    if (!inst->name || !inst->state) {
        glue_log_early(fmi, host, name, "%s: out of memory", MODEL_IDENTIFIER_STRING);
        mem_free(host, inst->name);
        mem_free(host, inst->state);
        mem_free(host, inst);
        return NULL;
    }
    memcpy(inst->name, name, len + 1);
    inst->debug = logging_on != 0;
    build_access(inst);
    start_values(inst);
    return inst;
}

void glue_free(Instance *inst) {
    GlueHost host;
    if (!inst) return;
    host = inst->host;
    mem_free(&host, inst->state);
    mem_free(&host, inst->name);
    mem_free(&host, inst);
}

GlueStatus glue_set_debug_logging(void *c, const char *fn, int logging_on, size_t n,
                                  const char *const categories[]) {
    Instance *inst = glue_enter(c, fn, ANY_PHASE);
    size_t k;
    int all = n == 0;       /* no list: every category */
    GlueStatus status = GLUE_OK;
    if (!inst) return GLUE_ERROR;
    if (n > 0 && !categories) {
        LOG_ERROR(inst, "%s: NULL categories with nCategories = %lu", fn, (unsigned long)n);
        return GLUE_ERROR;
    }
    for (k = 0; k < n; k++) {
        const char *cat = categories[k] ? categories[k] : "(null)";
        const char *const *known = inst->fmi->log_categories;
        while (*known && strcmp(cat, *known) != 0) known++;
        if (strcmp(cat, "logAll") == 0) all = 1;
        else if (!*known) {
            /* a harmless host mistake: the known categories still take effect */
            LOG_WARNING(inst, "%s: unknown log category '%s' ignored", fn, cat);
            status = GLUE_WARNING;
        }
    }
    /* warnings and errors are always reported; the switch concerns logAll */
    inst->debug = logging_on && all;
    return status;
}

GlueStatus glue_start_time(Instance *inst, const char *fn, double start_time) {
    if (!isfinite(start_time)) {
        LOG_ERROR(inst, "%s: startTime = %g is not finite", fn, start_time);
        return GLUE_ERROR;
    }
    inst->start_time = start_time;
    inst->time = start_time;
    return GLUE_OK;
}

GlueStatus glue_enter_initialization(void *c, const char *fn) {
    Instance *inst = glue_enter(c, fn, PHASE_INSTANTIATED);
    if (!inst) return GLUE_ERROR;
    inst->phase = PHASE_INITIALIZATION;
    return GLUE_OK;
}

/* A model failure: report the model's message and refuse all but getters and reset. */
static GlueStatus model_failed(Instance *inst, const char *fn, char *msg) {
    msg[MESSAGE_MAX - 1] = '\0';
    LOG_ERROR(inst, "%s", msg[0] ? msg : "the model failed without a message");
    LOG_DEBUG(inst, "%s failed; the instance accepts only getters, %sReset and "
              "%sFreeInstance now", fn, inst->fmi->prefix, inst->fmi->prefix);
    inst->phase = PHASE_ERROR;
    return GLUE_ERROR;
}

GlueStatus glue_exit_initialization(void *c, const char *fn) {
    Instance *inst = glue_enter(c, fn, PHASE_INITIALIZATION);
    char msg[MESSAGE_MAX];
    if (!inst) return GLUE_ERROR;
    msg[0] = '\0';
    if (model_initialize(&inst->v, inst->state, msg) != 0) return model_failed(inst, fn, msg);
    inst->time = inst->start_time;
    inst->phase = PHASE_STEP;   /* FMI 3 without event mode: straight into step mode */
    LOG_DEBUG(inst, "%s: initialized at t = %.17g", fn, inst->time);
    return GLUE_OK;
}

GlueStatus glue_terminate(void *c, const char *fn) {
    Instance *inst = glue_enter(c, fn, PHASE_STEP);
    if (!inst) return GLUE_ERROR;
    inst->phase = PHASE_TERMINATED;
    return GLUE_OK;
}

GlueStatus glue_reset(void *c, const char *fn) {
    Instance *inst = glue_enter(c, fn, ANY_PHASE);
    if (!inst) return GLUE_ERROR;
    start_values(inst);
    LOG_DEBUG(inst, "%s: start values restored", fn);
    return GLUE_OK;
}

/* ---- values ---- */

/* The first offence among vr[0..nvr), logged (the slow path of glue_check_refs). */
static int refuse_refs(Instance *inst, const char *fn, const unsigned vr[], size_t nvr,
                       int type, int setting) {
    const char *const *names = inst->fmi->type_names;
    size_t k;
    for (k = 0; k < nvr; k++) {
        const VariableInfo *var;
        if (vr[k] == TIME_VR && inst->fmi->has_time_variable && type == TYPE_REAL) {
            if (!setting) continue;
            LOG_ERROR(inst, "%s: time (vr %u) is the independent variable and cannot be set",
                      fn, vr[k]);
            return 0;
        }
        if (vr[k] >= (unsigned)N_VARIABLES) {
            LOG_ERROR(inst, "%s: value reference %u does not exist (%s has %d variables)", fn,
                      vr[k], MODEL_IDENTIFIER_STRING, N_VARIABLES);
            return 0;
        }
        var = &VARIABLES[vr[k]];
        if (var->type != type) {
            LOG_ERROR(inst, "%s: variable %s (vr %u) is of type %s, not %s", fn, var->name,
                      vr[k], names[var->type], names[type]);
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
                      "%sExitInitializationMode (phase is '%s')", fn, var->name, vr[k],
                      inst->fmi->prefix, phase_name(inst));
            return 0;
        }
    }
    return 1;
}

/* Everything a get/set checks, in the order the messages come: the phase, the arrays, each
 * reference; logs the first offence and returns 0 (the slow path, off the calls' hot path). */
static COLD int refused(Instance *inst, const char *fn, const unsigned vr[], size_t nvr,
                        const void *values, int type, int setting) {
    if (!glue_enter(inst, fn, setting ? SETTABLE : ANY_PHASE)) return 0;
    if (nvr > 0 && (!vr || !values)) {
        LOG_ERROR(inst, "%s: NULL value reference or value array for %lu variables", fn,
                  (unsigned long)nvr);
        return 0;
    }
    return refuse_refs(inst, fn, vr, nvr, type, setting);
}

/* The hot path of every get and set: one range check and one table look-up per reference
 * (access[]: its type, and whether it may be set in this phase); no message is built unless
 * the call is refused. Getting is allowed in every phase, setting in SETTABLE ones. */
static int refs_fit(Instance *inst, const char *fn, const unsigned vr[], size_t nvr,
                    const void *values, int type, int setting) {
    unsigned need = ACCESS_TYPE(type);
    size_t k;
    if (setting) {
        if (inst->phase == PHASE_STEP) need |= SET_IN_STEP;
        else if (inst->phase & (PHASE_INSTANTIATED | PHASE_INITIALIZATION))
            need |= SET_BEFORE_STEP;
        else return refused(inst, fn, vr, nvr, values, type, setting);
    }
    if (nvr == 0) return 1;
    if (!vr || !values) return refused(inst, fn, vr, nvr, values, type, setting);
    for (k = 0; k < nvr; k++)
        if (vr[k] > TIME_VR || (inst->access[vr[k]] & need) != need)
            return refused(inst, fn, vr, nvr, values, type, setting);
    return 1;
}

int glue_check_refs(Instance *inst, const char *fn, const unsigned vr[], size_t nvr,
                    const void *values, int type, int setting) {
    if (!refs_fit(inst, fn, vr, nvr, values, type, setting)) return 0;
    if (setting) ME_INPUTS_SET(inst);     /* a version's own get/set (fmi3 Boolean, Int64) */
    else ME_FRESH_OUTPUTS(inst);
    return 1;
}

/* The instance if c is one and the call may read or write vr[] now, else NULL (logged) */
static Instance *checked(void *c, const char *fn, const unsigned vr[], size_t nvr,
                         const void *values, int type, int setting) {
    Instance *inst = (Instance *)c;
    if (!inst || !refs_fit(inst, fn, vr, nvr, values, type, setting)) return NULL;
    return inst;
}

GlueStatus glue_get_reals(void *c, const char *fn, const unsigned vr[], size_t nvr,
                          double out[]) {
    Instance *inst = checked(c, fn, vr, nvr, out, TYPE_REAL, 0);
    size_t k;
    if (!inst) return GLUE_ERROR;
    ME_FRESH_OUTPUTS(inst);
    for (k = 0; k < nvr; k++) out[k] = vr[k] == TIME_VR ? inst->time : inst->v.r[vr[k]];
    return GLUE_OK;
}

GlueStatus glue_get_ints(void *c, const char *fn, const unsigned vr[], size_t nvr, int out[],
                         int type) {
    Instance *inst = checked(c, fn, vr, nvr, out, type, 0);
    size_t k;
    if (!inst) return GLUE_ERROR;
    ME_FRESH_OUTPUTS(inst);
    if (type == TYPE_BOOLEAN)
        for (k = 0; k < nvr; k++) out[k] = inst->v.i[vr[k]] != 0;
    else
        for (k = 0; k < nvr; k++) out[k] = inst->v.i[vr[k]];
    return GLUE_OK;
}

GlueStatus glue_get_strings(void *c, const char *fn, const unsigned vr[], size_t nvr,
                            const char *out[]) {
    Instance *inst = checked(c, fn, vr, nvr, out, TYPE_STRING, 0);
    size_t k;
    if (!inst) return GLUE_ERROR;
    for (k = 0; k < nvr; k++) out[k] = inst->v.s[VARIABLES[vr[k]].slot];
    return GLUE_OK;
}

GlueStatus glue_set_reals(void *c, const char *fn, const unsigned vr[], size_t nvr,
                          const double in[]) {
    Instance *inst = checked(c, fn, vr, nvr, in, TYPE_REAL, 1);
    size_t k;
    if (!inst) return GLUE_ERROR;
    for (k = 0; k < nvr; k++) inst->v.r[vr[k]] = in[k];
    ME_INPUTS_SET(inst);
    return GLUE_OK;
}

GlueStatus glue_set_ints(void *c, const char *fn, const unsigned vr[], size_t nvr,
                         const int in[], int type) {
    Instance *inst = checked(c, fn, vr, nvr, in, type, 1);
    size_t k;
    if (!inst) return GLUE_ERROR;
    if (type == TYPE_BOOLEAN)
        for (k = 0; k < nvr; k++) inst->v.i[vr[k]] = in[k] != 0;
    else
        for (k = 0; k < nvr; k++) inst->v.i[vr[k]] = in[k];
    ME_INPUTS_SET(inst);
    return GLUE_OK;
}

GlueStatus glue_set_strings(void *c, const char *fn, const unsigned vr[], size_t nvr,
                            const char *const in[]) {
    Instance *inst = checked(c, fn, vr, nvr, in, TYPE_STRING, 1);
    size_t k, len;
    if (!inst) return GLUE_ERROR;
    for (k = 0; k < nvr; k++) {
        const char *var = VARIABLES[vr[k]].name;
        if (!in[k]) {
            LOG_ERROR(inst, "%s: NULL value for %s", fn, var);
            return GLUE_ERROR;
        }
        for (len = 0; len < STRING_MAX && in[k][len]; len++) {}  /* bounded strlen */
        if (len >= STRING_MAX) {
            LOG_ERROR(inst, "%s: value for %s is longer than %d characters", fn, var,
                      STRING_MAX - 1);
            return GLUE_ERROR;
        }
    }
    for (k = 0; k < nvr; k++) copy_string(inst->v.s[VARIABLES[vr[k]].slot], in[k]);
    return GLUE_OK;
}

/* ---- stepping ---- */

GlueStatus glue_do_step(void *c, const char *fn, double t, double h) {
    Instance *inst = glue_enter(c, fn, PHASE_STEP);
    char msg[MESSAGE_MAX];
    if (!inst) return GLUE_ERROR;
    if (!isfinite(h) || h <= 0.0 || !isfinite(t)) {
        LOG_ERROR(inst, "%s: communication point %g and step size %g: the step size must be "
                  "finite and > 0, the point finite", fn, t, h);
        return GLUE_ERROR;
    }
    /* the host's grid may differ from our sum of steps by rounding, not by a step */
    if (fabs(t - inst->time) > 1e-9 * (fabs(inst->time) > 1.0 ? fabs(inst->time) : 1.0)) {
        LOG_ERROR(inst, "%s: communication point %.17g, but the FMU is at t = %.17g", fn, t,
                  inst->time);
        return GLUE_ERROR;
    }
    msg[0] = '\0';
    if (model_do_step(&inst->v, inst->state, t, h, msg) != 0) return model_failed(inst, fn, msg);
    inst->time = t + h;
    return GLUE_OK;
}

GlueStatus glue_unsupported(void *c, const char *fn, const char *why) {
    Instance *inst = (Instance *)c;
    if (inst) LOG_ERROR(inst, "%s is not supported: %s", fn, why);
    return GLUE_ERROR;
}

/* ---- FMU states ---- */

static size_t state_size(void) { return sizeof(FmuState) + MODEL_STATE_SIZE; }

static FmuState *ours(Instance *inst, const char *fn, void *p) {
    FmuState *s = (FmuState *)p;
    if (!s || s->magic != inst->fmi->state_magic) {
        LOG_ERROR(inst, "%s: not an FMU state of %s", fn, MODEL_IDENTIFIER_STRING);
        return NULL;
    }
    return s;
}

/* *state, if the host passes one (an earlier state of ours, to overwrite), else a new one */
static FmuState *state_to_fill(Instance *inst, const char *fn, void *const *state) {
    FmuState *s;
    if (*state) return ours(inst, fn, *state);
    if (!(s = (FmuState *)mem_alloc(&inst->host, state_size())))
        LOG_ERROR(inst, "%s: out of memory", fn);
    return s;
}

GlueStatus glue_get_state(void *c, const char *fn, void **state) {
    Instance *inst = glue_enter(c, fn, USABLE);
    FmuState *s;
    if (!inst) return GLUE_ERROR;
    if (!state) {
        LOG_ERROR(inst, "%s: NULL FMU state pointer", fn);
        return GLUE_ERROR;
    }
    if (!(s = state_to_fill(inst, fn, state))) return GLUE_ERROR;
    s->magic = inst->fmi->state_magic;
    s->phase = inst->phase;
    s->start_time = inst->start_time;
    s->time = inst->time;
    memcpy(&s->v, &inst->v, sizeof s->v);
    memcpy(s->state, inst->state, MODEL_STATE_SIZE);
    *state = s;
    return GLUE_OK;
}

GlueStatus glue_set_state(void *c, const char *fn, void *state) {
    Instance *inst = glue_enter(c, fn, USABLE);
    FmuState *s;
    if (!inst || !(s = ours(inst, fn, state))) return GLUE_ERROR;
    inst->phase = s->phase;
    inst->start_time = s->start_time;
    inst->time = s->time;
    memcpy(&inst->v, &s->v, sizeof inst->v);
    memcpy(inst->state, s->state, MODEL_STATE_SIZE);
    return GLUE_OK;
}

/* Allowed in every phase: a host must be able to release what it holds. */
GlueStatus glue_free_state(void *c, const char *fn, void **state) {
    Instance *inst = (Instance *)c;
    if (!inst) return GLUE_ERROR;
    if (!state || !*state) return GLUE_OK;
    if (!ours(inst, fn, *state)) return GLUE_ERROR;
    ((FmuState *)*state)->magic = 0;    /* a second free or use is then caught */
    mem_free(&inst->host, *state);
    *state = NULL;
    return GLUE_OK;
}

/* Serialised layout (native byte order: a blob is for the same binary only): the version's
 * blob_magic[8], then as unsigned: format, strlen(GUID), N_VARIABLES, N_STRINGS, STRING_MAX,
 * sizeof(Values), MODEL_STATE_SIZE; the GUID's bytes; then int phase, double start_time,
 * double time, Values, the state block. */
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
    return 8 + sizeof(unsigned) * BLOB_WORDS + strlen(MODEL_GUID) + sizeof(int) +
           2 * sizeof(double) + sizeof(Values) + MODEL_STATE_SIZE;
}

static unsigned char *put(unsigned char *p, const void *src, size_t n) {
    memcpy(p, src, n);
    return p + n;
}

static const unsigned char *get(const unsigned char *p, void *dst, size_t n) {
    memcpy(dst, p, n);
    return p + n;
}

GlueStatus glue_serialized_size(void *c, const char *fn, void *state, size_t *size) {
    Instance *inst = glue_enter(c, fn, USABLE);
    if (!inst || !ours(inst, fn, state)) return GLUE_ERROR;
    if (!size) {
        LOG_ERROR(inst, "%s: NULL size pointer", fn);
        return GLUE_ERROR;
    }
    *size = blob_size();
    return GLUE_OK;
}

GlueStatus glue_serialize(void *c, const char *fn, void *state, unsigned char out[],
                          size_t size) {
    Instance *inst = glue_enter(c, fn, USABLE);
    FmuState *s;
    unsigned words[BLOB_WORDS];
    unsigned char *p = out;
    int phase;
    if (!inst || !(s = ours(inst, fn, state))) return GLUE_ERROR;
    if (!out || size < blob_size()) {
        LOG_ERROR(inst, "%s: buffer of %lu bytes, %lu needed", fn, (unsigned long)size,
                  (unsigned long)blob_size());
        return GLUE_ERROR;
    }
    blob_header(words);
    p = put(p, inst->fmi->blob_magic, 8);
    p = put(p, words, sizeof words);
    p = put(p, MODEL_GUID, strlen(MODEL_GUID));
    phase = (int)s->phase;
    p = put(p, &phase, sizeof phase);
    p = put(p, &s->start_time, sizeof(double));
    p = put(p, &s->time, sizeof(double));
    p = put(p, &s->v, sizeof(Values));
    put(p, s->state, MODEL_STATE_SIZE);
    return GLUE_OK;
}

/* The header of a blob: 1 if it is of this FMU and build, else 0 (logged) */
static int blob_fits(Instance *inst, const char *fn, const unsigned char *p, size_t size) {
    static const char *const WORD_NAMES[BLOB_WORDS] = {
        "format version", " length", "N_VARIABLES", "N_STRINGS", "STRING_MAX",
        "sizeof(Values)", "MODEL_STATE_SIZE"};
    const char *token = inst->fmi->token;
    unsigned words[BLOB_WORDS];
    int k;
    if (size < 8 || memcmp(p, inst->fmi->blob_magic, 8) != 0) {
        LOG_ERROR(inst, "%s: not a serialized FMU state of this glue", fn);
        return 0;
    }
    if (size != blob_size()) {
        LOG_ERROR(inst, "%s: %lu bytes, %s expects %lu", fn, (unsigned long)size,
                  MODEL_IDENTIFIER_STRING, (unsigned long)blob_size());
        return 0;
    }
    p += 8;
    blob_header(words);
    for (k = 0; k < BLOB_WORDS; k++) {
        unsigned w;
        p = get(p, &w, sizeof w);
        if (w != words[k]) {
            LOG_ERROR(inst, "%s: %s%s is %u in the state, %u in %s", fn, k == 1 ? token : "",
                      WORD_NAMES[k], w, words[k], MODEL_IDENTIFIER_STRING);
            return 0;
        }
    }
    if (memcmp(p, MODEL_GUID, strlen(MODEL_GUID)) != 0) {
        LOG_ERROR(inst, "%s: the state is of another FMU (%s %.*s, expected %s)", fn, token,
                  (int)strlen(MODEL_GUID), (const char *)p, MODEL_GUID);
        return 0;
    }
    return 1;
}

GlueStatus glue_deserialize(void *c, const char *fn, const unsigned char in[], size_t size,
                            void **state) {
    Instance *inst = glue_enter(c, fn, USABLE);
    const unsigned char *p = in;
    FmuState *s;
    int phase;
    if (!inst) return GLUE_ERROR;
    if (!state || !in) {
        LOG_ERROR(inst, "%s: NULL argument", fn);
        return GLUE_ERROR;
    }
    if (!blob_fits(inst, fn, in, size)) return GLUE_ERROR;
    p += 8 + sizeof(unsigned) * BLOB_WORDS + strlen(MODEL_GUID);
    p = get(p, &phase, sizeof phase);
    if (phase != PHASE_INSTANTIATED && phase != PHASE_INITIALIZATION && phase != PHASE_STEP &&
        phase != PHASE_TERMINATED) {
        LOG_ERROR(inst, "%s: invalid phase %d in the state", fn, phase);
        return GLUE_ERROR;
    }
    if (!(s = state_to_fill(inst, fn, state))) return GLUE_ERROR;
    s->magic = inst->fmi->state_magic;
    s->phase = (Phase)phase;
    p = get(p, &s->start_time, sizeof(double));
    p = get(p, &s->time, sizeof(double));
    p = get(p, &s->v, sizeof(Values));
    get(p, s->state, MODEL_STATE_SIZE);
    *state = s;
    return GLUE_OK;
}
