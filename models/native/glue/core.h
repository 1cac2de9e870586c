/*
 * The FMI glue's core, written once for FMI 2 and FMI 3 (and the Model Exchange entry
 * points): the instance and its phase, logging, the variable table and value-reference
 * checks, getting and setting values, initialisation and stepping, FMU states and their
 * serialisation. The version files (fmi2/fmi2_glue.c, fmi3/fmi3_glue.c) only have the
 * FMI signatures: they describe their version once (a GlueVersion), turn their arguments
 * into these calls and their GlueStatus into the version's status (the same numbers).
 *
 * Compiled with one model file and its variables.h, so its external names carry the FMU's
 * prefix when the build gives one (src/names.h: MGL_NAME).
 */
#ifndef GLUE_CORE_H
#define GLUE_CORE_H

#include <stddef.h>

#include "model.h"

/* The values of fmi2Status and fmi3Status (OK, Warning, Discard, Error are 0..3 in both) */
typedef enum { GLUE_OK = 0, GLUE_WARNING = 1, GLUE_DISCARD = 2, GLUE_ERROR = 3 } GlueStatus;

/* The instance's phase; one bit each, so that a function names the phases it allows */
typedef enum {
    PHASE_INSTANTIATED = 1,
    PHASE_INITIALIZATION = 2,
    PHASE_STEP = 4,             /* FMI 2 "step complete", FMI 3 "step mode" */
    PHASE_TERMINATED = 8,
    PHASE_ERROR = 16
} Phase;

#define ANY_PHASE 31u
#define USABLE (ANY_PHASE & ~(unsigned)PHASE_ERROR)
#define SETTABLE ((unsigned)(PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP))

#if defined(__GNUC__)
#define PRINTF_LIKE(f, a) __attribute__((format(printf, f, a)))
#else
#define PRINTF_LIKE(f, a)
#endif

/* What the host gave at instantiation, kept by the instance (the host need not keep it).
 * logger is the host's logger function of this FMI version, which only the version's send
 * casts back; allocate/release are the host's memory functions, or NULL for the C library. */
typedef struct {
    void (*logger)(void);
    void *env;
    void *(*allocate)(size_t n, size_t size);
    void (*release)(void *p);
} GlueHost;

/* One FMI version, described once by its glue file */
typedef struct {
    const char *prefix;                 /* "fmi2": function names in messages */
    const char *type_names[4];          /* by TYPE_*: "Real" / "Float64", ... */
    const char *phase_names[5];         /* by bit of Phase */
    const char *const *log_categories;  /* the categories besides logAll, NULL-terminated */
    const char *token;                  /* "GUID" / "token" in messages */
    char blob_magic[8];                 /* first bytes of a serialised FMU state */
    unsigned state_magic;               /* first word of an FMU state in memory */
    int has_time_variable;              /* FMI 3: time is Float64 TIME_VR, get only */
    /* gives text (a finished message) to the host's logger as this version calls it */
    void (*send)(const GlueHost *host, const char *instance_name, GlueStatus status,
                 const char *category, const char *text);
} GlueVersion;

#define TIME_VR ((unsigned)N_VARIABLES)

typedef struct {
    const GlueVersion *fmi;
    GlueHost host;
    char *name;
    int debug;                  /* logAll messages on */
    Phase phase;
    double start_time;
    double time;
    Values v;
    void *state;                /* MODEL_STATE_SIZE bytes */
    /* by value reference: the GETTABLE bit of its type, and SETTABLE_* bits of the
     * phases in which it may be set (built at instantiation from VARIABLES) */
    unsigned char access[N_VARIABLES + 1];
} Instance;

/* An FMU state (fmi2FMUstate, fmi3FMUState): everything the continuation of a run depends
 * on. */
typedef struct {
    unsigned magic;             /* the version's state_magic: catches a foreign pointer */
    Phase phase;
    double start_time;
    double time;
    Values v;
    unsigned char state[];      /* MODEL_STATE_SIZE bytes */
} FmuState;

#define glue_log_early MGL_NAME(glue_log_early)
#define glue_log MGL_NAME(glue_log)
#define glue_enter MGL_NAME(glue_enter)
#define glue_instantiate MGL_NAME(glue_instantiate)
#define glue_free MGL_NAME(glue_free)
#define glue_set_debug_logging MGL_NAME(glue_set_debug_logging)
#define glue_start_time MGL_NAME(glue_start_time)
#define glue_enter_initialization MGL_NAME(glue_enter_initialization)
#define glue_exit_initialization MGL_NAME(glue_exit_initialization)
#define glue_terminate MGL_NAME(glue_terminate)
#define glue_reset MGL_NAME(glue_reset)
#define glue_check_refs MGL_NAME(glue_check_refs)
#define glue_get_reals MGL_NAME(glue_get_reals)
#define glue_get_ints MGL_NAME(glue_get_ints)
#define glue_get_strings MGL_NAME(glue_get_strings)
#define glue_set_reals MGL_NAME(glue_set_reals)
#define glue_set_ints MGL_NAME(glue_set_ints)
#define glue_set_strings MGL_NAME(glue_set_strings)
#define glue_do_step MGL_NAME(glue_do_step)
#define glue_unsupported MGL_NAME(glue_unsupported)
#define glue_get_state MGL_NAME(glue_get_state)
#define glue_set_state MGL_NAME(glue_set_state)
#define glue_free_state MGL_NAME(glue_free_state)
#define glue_serialized_size MGL_NAME(glue_serialized_size)
#define glue_serialize MGL_NAME(glue_serialize)
#define glue_deserialize MGL_NAME(glue_deserialize)

/* ---- logging: errors and warnings always reach the host, logAll only with debug on ---- */

/* An error before there is an instance (instantiation refused) */
void PRINTF_LIKE(4, 5) glue_log_early(const GlueVersion *fmi, const GlueHost *host,
                                      const char *name, const char *fmt, ...);
void PRINTF_LIKE(4, 5) glue_log(const Instance *inst, GlueStatus status, const char *category,
                                const char *fmt, ...);

#define LOG_ERROR(inst, ...) glue_log(inst, GLUE_ERROR, "logStatusError", __VA_ARGS__)
#define LOG_WARNING(inst, ...) glue_log(inst, GLUE_WARNING, "logStatusWarning", __VA_ARGS__)
/* no formatting at all unless debug logging is on */
#define LOG_DEBUG(inst, ...) \
    ((inst)->debug ? glue_log(inst, GLUE_OK, "logAll", __VA_ARGS__) : (void)0)

/* ---- the instance ---- */

/* The instance if c is one and fn is allowed in its phase (a mask of Phase bits), else NULL
 * (logged when c is an instance). */
Instance *glue_enter(void *c, const char *fn, unsigned allowed);

/* A new instance with the start values (the version has checked its own arguments: GUID,
 * kind), or NULL with the reason logged: a variable table that does not fit Values, no
 * memory. */
Instance *glue_instantiate(const GlueVersion *fmi, const GlueHost *host, const char *name,
                           int logging_on);
void glue_free(Instance *inst);

GlueStatus glue_set_debug_logging(void *c, const char *fn, int logging_on, size_t n,
                                  const char *const categories[]);
/* the start time of the run (fmi2SetupExperiment, fmi3EnterInitializationMode) */
GlueStatus glue_start_time(Instance *inst, const char *fn, double start_time);
GlueStatus glue_enter_initialization(void *c, const char *fn);
GlueStatus glue_exit_initialization(void *c, const char *fn);
GlueStatus glue_terminate(void *c, const char *fn);
GlueStatus glue_reset(void *c, const char *fn);

/* ---- values: all references are checked before anything is written, so a refused call
 * changes nothing ---- */

/* vr[0..nvr) exist, are of the type and, when setting, may be set now; 1 if so, else 0
 * with the first offence logged */
int glue_check_refs(Instance *inst, const char *fn, const unsigned vr[], size_t nvr,
                    const void *values, int type, int setting);

GlueStatus glue_get_reals(void *c, const char *fn, const unsigned vr[], size_t nvr,
                          double out[]);
/* Integer, or Boolean (type TYPE_BOOLEAN: 0/1) as int */
GlueStatus glue_get_ints(void *c, const char *fn, const unsigned vr[], size_t nvr, int out[],
                         int type);
/* The pointers stay valid until the next call that changes the instance */
GlueStatus glue_get_strings(void *c, const char *fn, const unsigned vr[], size_t nvr,
                            const char *out[]);
GlueStatus glue_set_reals(void *c, const char *fn, const unsigned vr[], size_t nvr,
                          const double in[]);
/* Integer, or Boolean (type TYPE_BOOLEAN: stored as 0/1) */
GlueStatus glue_set_ints(void *c, const char *fn, const unsigned vr[], size_t nvr,
                         const int in[], int type);
GlueStatus glue_set_strings(void *c, const char *fn, const unsigned vr[], size_t nvr,
                            const char *const in[]);

/* ---- stepping ---- */

/* One communication step from t of length h (checked: finite, h > 0, t where the FMU is) */
GlueStatus glue_do_step(void *c, const char *fn, double t, double h);

/* A version's function that only forwards to the core (fmi2Terminate, fmi3Reset, ...; with
 * one more argument: fmi2GetFMUstate, ...), defined in one line by its glue file */
#define GLUE_FORWARD(status, fn, instance, core_fn) \
    status fn(instance c) { return (status)core_fn(c, #fn); }
#define GLUE_FORWARD1(status, fn, instance, arg, core_fn) \
    status fn(instance c, arg a) { return (status)core_fn(c, #fn, a); }

/* fmiError with "<fn> is not supported: <why>" */
GlueStatus glue_unsupported(void *c, const char *fn, const char *why);

/* ---- FMU states: a copy of the phase, times, values and state block ---- */

/* *state NULL: a new one; else an earlier one of ours, overwritten */
GlueStatus glue_get_state(void *c, const char *fn, void **state);
GlueStatus glue_set_state(void *c, const char *fn, void *state);
GlueStatus glue_free_state(void *c, const char *fn, void **state);
GlueStatus glue_serialized_size(void *c, const char *fn, void *state, size_t *size);
GlueStatus glue_serialize(void *c, const char *fn, void *state, unsigned char out[],
                          size_t size);
GlueStatus glue_deserialize(void *c, const char *fn, const unsigned char in[], size_t size,
                            void **state);

#endif
