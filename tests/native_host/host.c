/* host.c -- a small FMI 2.0 co-simulation host for the native FMUs' cross-platform check.
 *
 * Portable C99, no FMI library: only the FMI 2 headers (fmi2FunctionTypes.h and the two it
 * includes). The shared libraries are loaded with dlopen/dlsym (POSIX) or LoadLibraryA/
 * GetProcAddress (Windows, chosen by _WIN32). Everything scenario-specific comes from a plain
 * text "plan" written by tests/native_host/run_host.py from the scenario JSON and the FMUs'
 * modelDescription.xml; the algorithm is the fixed-step Gauss-Seidel master of cosim
 * (cosim/stepping.py), call for call:
 *
 *   for each FMU (stepping order): fmi2Instantiate, fmi2SetupExperiment(no tolerance, stop)
 *   every "param" value, in plan order (fmi2Set<Type>)
 *   each FMU: fmi2EnterInitializationMode
 *   each FMU in order: set its connected inputs from the value store, get its outputs
 *   each FMU: fmi2ExitInitializationMode; then each FMU: get its outputs
 *   for k = 0 .. N-1:  apply the events of step k; write trace row k;
 *                      t = start + k * h;
 *                      each FMU in order: set inputs, fmi2DoStep(t, h, true), get outputs
 *   apply the events of step N; write trace row N; each FMU: fmi2Terminate, fmi2FreeInstance
 *
 * Usage:  host PLAN TRACE        (host --version prints the version and exits)
 *
 * Plan lines (fields separated by blanks; '#' starts a comment line; "rest" = to end of line):
 *   experiment START STEP STOP N_STEPS
 *   fmu NAME GUID RESOURCE_URI LIBRARY_PATH(rest)       (stepping order = order of these lines)
 *   param FMU KIND VR VALUE                             (KIND S: VALUE is the rest of the line)
 *   slot FMU KIND VR          an output the host reads after each step; slots are numbered 0..
 *   input FMU KIND VR SLOT    an input set from a slot before each step
 *   event STEP FMU KIND VR VALUE                        (applied before the steps of STEP)
 *   record SLOT LABEL         one trace column
 * KIND is R (Real), I (Integer), B (Boolean) or S (String, param/event only). A Real value is
 * either a decimal number or "b:" and the 16 hex digits of its IEEE 754 binary64 bit pattern
 * (exact on every C library); a Boolean is true, false, 1 or 0.
 *
 * Trace: a '#' header line, then one line per grid point k = 0..N: k and each recorded value
 * (Reals with "%.17g", which reads back to the same double; Integer/Boolean as integers).
 *
 * Every fmi2 status is checked: OK goes on, Warning is reported on stderr and goes on, anything
 * else (Discard, Error, Fatal, Pending) stops the run: exit status 1. Bad usage/plan: 2.
 * The FMUs' log messages go to stderr.
 */

#ifdef _WIN32
#ifndef __USE_MINGW_ANSI_STDIO
#define __USE_MINGW_ANSI_STDIO 1 /* C99 printf/strtod under mingw-w64 */
#endif
#define WIN32_LEAN_AND_MEAN
#include <windows.h>
#else
#include <dlfcn.h>
#endif

#include <errno.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#define HOST_VERSION "maglev native host 1.0"
#define FMI2_VERSION "2.0" /* what fmi2GetVersion must return (fmi2Version of fmi2Functions.h) */

#define MAX_FMUS 8
#define MAX_IO 256 /* per FMU and kind, inputs and outputs each */
#define MAX_SLOTS 1024
#define MAX_PARAMS 512
#define MAX_EVENTS 256
#define MAX_RECORD 64
#define MAX_LINE 8192
#define MAX_WARNINGS 20 /* Warning statuses reported per FMU */

/* the symbol loaders copy a data/function address into a function pointer: same size needed */
typedef char function_pointer_size_check[sizeof(void (*)(void)) == sizeof(void *) ? 1 : -1];

enum { K_REAL, K_INTEGER, K_BOOLEAN, K_STRING, N_KINDS };
static const char KIND_LETTERS[N_KINDS + 1] = "RIBS";

#ifdef _WIN32
typedef HMODULE Library;
#else
typedef void *Library;
#endif

typedef struct {
    int kind;
    fmi2ValueReference vr;
    double real;
    int integer; /* Integer and Boolean */
    char *string;
} Value;

typedef struct {
    size_t n;
    fmi2ValueReference vr[MAX_IO];
    int slot[MAX_IO];
    fmi2Real real[MAX_IO];
    fmi2Integer integer[MAX_IO]; /* also fmi2Boolean (int) */
} IoList;

typedef struct {
    char *name, *guid, *resources, *library;
    Library lib;
    fmi2Component comp;
    int worst;    /* worst status seen (decides whether fmi2Terminate may be called) */
    int warnings; /* Warning statuses seen */
    int terminated;
    IoList get[3], set[3];
    fmi2GetVersionTYPE *getVersion;
    fmi2GetTypesPlatformTYPE *getTypesPlatform;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2GetRealTYPE *getReal;
    fmi2GetIntegerTYPE *getInteger;
    fmi2GetBooleanTYPE *getBoolean;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetBooleanTYPE *setBoolean;
    fmi2SetStringTYPE *setString;
    fmi2DoStepTYPE *doStep;
} Fmu;

typedef struct {
    int fmu;
    Value v;
} Assignment;

typedef struct {
    long step;
    int fmu;
    Value v;
} Event;

typedef struct {
    int fmu;
    int kind;
    double real;
    int integer;
} Slot;

typedef struct {
    int have_experiment;
    double start, step, stop;
    long n_steps;
    int n_fmus;
    Fmu fmu[MAX_FMUS];
    int n_params;
    Assignment param[MAX_PARAMS];
    int n_events;
    Event event[MAX_EVENTS];
    int n_slots;
    Slot slot[MAX_SLOTS];
    int n_record;
    int record[MAX_RECORD];
    char *label[MAX_RECORD];
} Plan;

static Plan plan; /* large: static storage, zero-initialised */

/* ------------------------------------------------------------------------------------------ */
/* small helpers */

static char *copy_string(const char *s) {
    size_t n = strlen(s) + 1;
    char *c = malloc(n);
    if (c) memcpy(c, s, n);
    return c;
}

static const char *status_name(int st) {
    switch (st) {
    case fmi2OK: return "OK";
    case fmi2Warning: return "Warning";
    case fmi2Discard: return "Discard";
    case fmi2Error: return "Error";
    case fmi2Fatal: return "Fatal";
    case fmi2Pending: return "Pending";
    default: return "(invalid status)";
    }
}

/* the FMUs' log messages: the message is a printf format for the trailing arguments */
static void host_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                        fmi2String category, fmi2String message, ...) {
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s] %s %s: ", instance ? instance : "?", status_name((int)status),
            category ? category : "");
    if (message) {
        va_start(ap, message);
        vfprintf(stderr, message, ap);
        va_end(ap);
    }
    fputc('\n', stderr);
}

/* a status of fmi2 call `fn` of FMU f at step k: 1 to go on, 0 to stop */
static int check(fmi2Status status, Fmu *f, const char *fn, long k) {
    int st = (int)status;
    if (st > f->worst) f->worst = st;
    if (st == fmi2OK) return 1;
    if (st == fmi2Warning) {
        f->warnings++;
        if (f->warnings <= MAX_WARNINGS)
            fprintf(stderr, "host: %s: %s returned Warning at step %ld\n", f->name, fn, k);
        if (f->warnings == MAX_WARNINGS)
            fprintf(stderr, "host: %s: further warnings are not shown\n", f->name);
        return 1;
    }
    fprintf(stderr, "host: %s: %s returned %s at step %ld (t = %.17g)\n", f->name, fn,
            status_name(st), k, plan.start + (double)k * plan.step);
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* shared libraries */

static int open_library(Fmu *f) {
#ifdef _WIN32
    f->lib = LoadLibraryA(f->library);
    if (!f->lib) {
        fprintf(stderr, "host: %s: cannot load %s (Windows error %lu)\n", f->name, f->library,
                (unsigned long)GetLastError());
        return 0;
    }
#else
    f->lib = dlopen(f->library, RTLD_NOW | RTLD_LOCAL);
    if (!f->lib) {
        const char *why = dlerror();
        fprintf(stderr, "host: %s: cannot load %s: %s\n", f->name, f->library,
                why ? why : "unknown error");
        return 0;
    }
#endif
    return 1;
}

static void close_library(Fmu *f) {
    if (!f->lib) return;
#ifdef _WIN32
    FreeLibrary(f->lib);
#else
    dlclose(f->lib);
#endif
    f->lib = NULL;
}

/* look up `name` and store its address in the function pointer at `target` */
static int load_symbol(Fmu *f, const char *name, void *target) {
#ifdef _WIN32
    FARPROC p = GetProcAddress(f->lib, name);
#else
    void *p = dlsym(f->lib, name);
#endif
    if (!p) {
        fprintf(stderr, "host: %s: %s does not export %s\n", f->name, f->library, name);
        return 0;
    }
    memcpy(target, &p, sizeof p);
    return 1;
}

static int load_api(Fmu *f) {
    struct {
        const char *name;
        void *target;
    } table[] = {
        {"fmi2GetVersion", &f->getVersion},
        {"fmi2GetTypesPlatform", &f->getTypesPlatform},
        {"fmi2Instantiate", &f->instantiate},
        {"fmi2FreeInstance", &f->freeInstance},
        {"fmi2SetupExperiment", &f->setupExperiment},
        {"fmi2EnterInitializationMode", &f->enterInitializationMode},
        {"fmi2ExitInitializationMode", &f->exitInitializationMode},
        {"fmi2Terminate", &f->terminate},
        {"fmi2GetReal", &f->getReal},
        {"fmi2GetInteger", &f->getInteger},
        {"fmi2GetBoolean", &f->getBoolean},
        {"fmi2SetReal", &f->setReal},
        {"fmi2SetInteger", &f->setInteger},
        {"fmi2SetBoolean", &f->setBoolean},
        {"fmi2SetString", &f->setString},
        {"fmi2DoStep", &f->doStep},
    };
    size_t i;
    const char *version, *platform;
    if (!open_library(f)) return 0;
    for (i = 0; i < sizeof table / sizeof table[0]; i++)
        if (!load_symbol(f, table[i].name, table[i].target)) return 0;
    version = f->getVersion();
    platform = f->getTypesPlatform();
    if (!version || strcmp(version, FMI2_VERSION) != 0) {
        fprintf(stderr, "host: %s: fmi2GetVersion gives %s, need %s\n", f->name,
                version ? version : "NULL", FMI2_VERSION);
        return 0;
    }
    if (!platform || strcmp(platform, fmi2TypesPlatform) != 0) {
        fprintf(stderr, "host: %s: fmi2GetTypesPlatform gives %s, need %s\n", f->name,
                platform ? platform : "NULL", fmi2TypesPlatform);
        return 0;
    }
    return 1;
}

/* ------------------------------------------------------------------------------------------ */
/* the plan */

static const char *plan_file;
static long plan_line;

static int plan_error(const char *what, const char *detail) {
    fprintf(stderr, "host: %s:%ld: %s%s%s\n", plan_file, plan_line, what, detail ? ": " : "",
            detail ? detail : "");
    return 0;
}

/* the next blank-separated field of *p (NUL-terminated in place), or NULL at the end */
static char *field(char **p) {
    char *s = *p, *start;
    while (*s == ' ' || *s == '\t') s++;
    if (!*s) {
        *p = s;
        return NULL;
    }
    start = s;
    while (*s && *s != ' ' && *s != '\t') s++;
    if (*s) *s++ = '\0';
    *p = s;
    return start;
}

/* the rest of the line after leading blanks, or NULL if empty */
static char *rest(char **p) {
    char *s = *p;
    while (*s == ' ' || *s == '\t') s++;
    *p = s + strlen(s);
    return *s ? s : NULL;
}

static int parse_real(const char *s, double *out) {
    char *end;
    errno = 0;
    if (s[0] == 'b' && s[1] == ':') {
        unsigned long long bits;
        if (strlen(s + 2) != 16) return 0;
        bits = strtoull(s + 2, &end, 16);
        if (*end || errno) return 0;
        memcpy(out, &bits, sizeof *out);
        return 1;
    }
    *out = strtod(s, &end);
    return end != s && !*end && errno != ERANGE;
}

static int parse_long(const char *s, long *out) {
    char *end;
    errno = 0;
    *out = strtol(s, &end, 10);
    return end != s && !*end && !errno;
}

static int parse_int(const char *s, int *out) {
    long v;
    if (!parse_long(s, &v) || v < INT_MIN || v > INT_MAX) return 0;
    *out = (int)v;
    return 1;
}

static int parse_bool(const char *s, int *out) {
    if (!strcmp(s, "true") || !strcmp(s, "1")) *out = fmi2True;
    else if (!strcmp(s, "false") || !strcmp(s, "0")) *out = fmi2False;
    else return 0;
    return 1;
}

static int parse_kind(const char *s, int allow_string) {
    const char *c;
    if (!s || strlen(s) != 1 || !(c = strchr(KIND_LETTERS, s[0]))) return -1;
    if (c - KIND_LETTERS == K_STRING && !allow_string) return -1;
    return (int)(c - KIND_LETTERS);
}

static int find_fmu(const char *name) {
    int i;
    for (i = 0; name && i < plan.n_fmus; i++)
        if (!strcmp(plan.fmu[i].name, name)) return i;
    return -1;
}

/* FMU KIND VR VALUE (the value of kind S is the rest of the line) */
static int parse_assignment(char **p, int *fmu, Value *v) {
    char *name = field(p), *kind = field(p), *vr = field(p), *value;
    long n;
    if ((*fmu = find_fmu(name)) < 0) return plan_error("unknown FMU", name);
    if ((v->kind = parse_kind(kind, 1)) < 0) return plan_error("bad kind", kind);
    if (!vr || !parse_long(vr, &n) || n < 0 || (unsigned long)n > 0xFFFFFFFFUL)
        return plan_error("bad value reference", vr);
    v->vr = (fmi2ValueReference)n;
    value = v->kind == K_STRING ? rest(p) : field(p);
    if (!value) return plan_error("value missing", NULL);
    switch (v->kind) {
    case K_REAL: if (!parse_real(value, &v->real)) return plan_error("bad Real", value); break;
    case K_INTEGER:
        if (!parse_int(value, &v->integer)) return plan_error("bad Integer", value);
        break;
    case K_BOOLEAN:
        if (!parse_bool(value, &v->integer)) return plan_error("bad Boolean", value);
        break;
    default:
        if (!(v->string = copy_string(value))) return plan_error("out of memory", NULL);
    }
    return 1;
}

/* FMU KIND VR (a Real, Integer or Boolean variable): appended to the FMU's get or set list */
static int parse_io(char **p, int *fmu, int *kind, IoList **list, int is_input) {
    char *name = field(p), *k = field(p), *vr = field(p);
    long n;
    IoList *l;
    if ((*fmu = find_fmu(name)) < 0) return plan_error("unknown FMU", name);
    if ((*kind = parse_kind(k, 0)) < 0) return plan_error("bad kind (R, I or B)", k);
    if (!vr || !parse_long(vr, &n) || n < 0 || (unsigned long)n > 0xFFFFFFFFUL)
        return plan_error("bad value reference", vr);
    l = is_input ? &plan.fmu[*fmu].set[*kind] : &plan.fmu[*fmu].get[*kind];
    if (l->n >= MAX_IO) return plan_error("too many variables of one kind", name);
    l->vr[l->n] = (fmi2ValueReference)n;
    *list = l;
    return 1;
}

static int parse_line(char *line) {
    char *p = line, *key = field(&p), *a, *b, *c, *d;
    if (!key || key[0] == '#') return 1;
    if (!strcmp(key, "experiment")) {
        a = field(&p), b = field(&p), c = field(&p), d = field(&p);
        if (!d || !parse_real(a, &plan.start) || !parse_real(b, &plan.step) ||
            !parse_real(c, &plan.stop) || !parse_long(d, &plan.n_steps) ||
            plan.n_steps < 0 || !(plan.step > 0.0))
            return plan_error("experiment START STEP STOP N_STEPS expected", NULL);
        plan.have_experiment = 1;
    } else if (!strcmp(key, "fmu")) {
        Fmu *f;
        a = field(&p), b = field(&p), c = field(&p), d = rest(&p);
        if (!d) return plan_error("fmu NAME GUID RESOURCE_URI LIBRARY expected", NULL);
        if (plan.n_fmus >= MAX_FMUS) return plan_error("too many FMUs", a);
        if (find_fmu(a) >= 0) return plan_error("FMU named twice", a);
        f = &plan.fmu[plan.n_fmus];
        f->name = copy_string(a), f->guid = copy_string(b);
        f->resources = copy_string(c), f->library = copy_string(d);
        if (!f->name || !f->guid || !f->resources || !f->library)
            return plan_error("out of memory", NULL);
        plan.n_fmus++;
    } else if (!strcmp(key, "param")) {
        Assignment *s = &plan.param[plan.n_params];
        if (plan.n_params >= MAX_PARAMS) return plan_error("too many params", NULL);
        if (!parse_assignment(&p, &s->fmu, &s->v)) return 0;
        plan.n_params++;
    } else if (!strcmp(key, "event")) {
        Event *e = &plan.event[plan.n_events];
        if (plan.n_events >= MAX_EVENTS) return plan_error("too many events", NULL);
        a = field(&p);
        if (!a || !parse_long(a, &e->step) || e->step < 0) return plan_error("bad step", a);
        if (!parse_assignment(&p, &e->fmu, &e->v)) return 0;
        plan.n_events++;
    } else if (!strcmp(key, "slot")) {
        Slot *s = &plan.slot[plan.n_slots];
        IoList *l;
        if (plan.n_slots >= MAX_SLOTS) return plan_error("too many slots", NULL);
        if (!parse_io(&p, &s->fmu, &s->kind, &l, 0)) return 0;
        l->slot[l->n++] = plan.n_slots++;
    } else if (!strcmp(key, "input")) {
        int fmu, kind, slot;
        IoList *l;
        if (!parse_io(&p, &fmu, &kind, &l, 1)) return 0;
        a = field(&p);
        if (!a || !parse_int(a, &slot) || slot < 0 || slot >= plan.n_slots)
            return plan_error("bad slot (slots are declared before their use)", a);
        if (plan.slot[slot].kind != kind) return plan_error("slot of another kind", a);
        l->slot[l->n++] = slot;
    } else if (!strcmp(key, "record")) {
        int slot;
        a = field(&p), b = rest(&p);
        if (plan.n_record >= MAX_RECORD) return plan_error("too many record columns", NULL);
        if (!a || !parse_int(a, &slot) || slot < 0 || slot >= plan.n_slots)
            return plan_error("bad slot", a);
        plan.record[plan.n_record] = slot;
        plan.label[plan.n_record] = copy_string(b ? b : a);
        if (!plan.label[plan.n_record++]) return plan_error("out of memory", NULL);
    } else {
        return plan_error("unknown line", key);
    }
    if (field(&p)) return plan_error("extra fields at the end of the line", NULL);
    return 1;
}

static int read_plan(const char *path) {
    char line[MAX_LINE];
    FILE *in = fopen(path, "rb");
    int ok = 1;
    plan_file = path;
    if (!in) {
        fprintf(stderr, "host: cannot open plan %s: %s\n", path, strerror(errno));
        return 0;
    }
    while (ok && fgets(line, sizeof line, in)) {
        size_t n = strlen(line);
        plan_line++;
        if (n && line[n - 1] != '\n' && !feof(in)) {
            ok = plan_error("line too long", NULL);
            break;
        }
        while (n && (line[n - 1] == '\n' || line[n - 1] == '\r')) line[--n] = '\0';
        ok = parse_line(line);
    }
    if (ok && ferror(in)) ok = plan_error("read error", strerror(errno));
    fclose(in);
    if (ok && !plan.have_experiment) ok = plan_error("no experiment line", NULL);
    if (ok && plan.n_fmus == 0) ok = plan_error("no fmu line", NULL);
    return ok;
}

/* ------------------------------------------------------------------------------------------ */
/* the run */

static int set_value(Fmu *f, const Value *v, const char *what, long k) {
    fmi2Status st;
    const char *fn;
    switch (v->kind) {
    case K_REAL:
        fn = "fmi2SetReal";
        st = f->setReal(f->comp, &v->vr, 1, &v->real);
        break;
    case K_INTEGER:
        fn = "fmi2SetInteger";
        st = f->setInteger(f->comp, &v->vr, 1, &v->integer);
        break;
    case K_BOOLEAN:
        fn = "fmi2SetBoolean";
        st = f->setBoolean(f->comp, &v->vr, 1, &v->integer);
        break;
    default: {
        fmi2String s = v->string;
        fn = "fmi2SetString";
        st = f->setString(f->comp, &v->vr, 1, &s);
    }
    }
    if ((int)st != fmi2OK) fprintf(stderr, "host: %s: %s(vr %u) for %s\n", f->name, fn,
                                   (unsigned)v->vr, what);
    return check(st, f, fn, k);
}

/* copy the slots feeding f's inputs into its buffers and set them */
static int set_inputs(Fmu *f, long k) {
    size_t j;
    IoList *l = &f->set[K_REAL];
    if (l->n) {
        for (j = 0; j < l->n; j++) l->real[j] = plan.slot[l->slot[j]].real;
        if (!check(f->setReal(f->comp, l->vr, l->n, l->real), f, "fmi2SetReal", k)) return 0;
    }
    l = &f->set[K_INTEGER];
    if (l->n) {
        for (j = 0; j < l->n; j++) l->integer[j] = plan.slot[l->slot[j]].integer;
        if (!check(f->setInteger(f->comp, l->vr, l->n, l->integer), f, "fmi2SetInteger", k))
            return 0;
    }
    l = &f->set[K_BOOLEAN];
    if (l->n) {
        for (j = 0; j < l->n; j++) l->integer[j] = plan.slot[l->slot[j]].integer;
        if (!check(f->setBoolean(f->comp, l->vr, l->n, l->integer), f, "fmi2SetBoolean", k))
            return 0;
    }
    return 1;
}

/* get f's outputs into their slots */
static int get_outputs(Fmu *f, long k) {
    size_t j;
    IoList *l = &f->get[K_REAL];
    if (l->n) {
        if (!check(f->getReal(f->comp, l->vr, l->n, l->real), f, "fmi2GetReal", k)) return 0;
        for (j = 0; j < l->n; j++) plan.slot[l->slot[j]].real = l->real[j];
    }
    l = &f->get[K_INTEGER];
    if (l->n) {
        if (!check(f->getInteger(f->comp, l->vr, l->n, l->integer), f, "fmi2GetInteger", k))
            return 0;
        for (j = 0; j < l->n; j++) plan.slot[l->slot[j]].integer = l->integer[j];
    }
    l = &f->get[K_BOOLEAN];
    if (l->n) {
        if (!check(f->getBoolean(f->comp, l->vr, l->n, l->integer), f, "fmi2GetBoolean", k))
            return 0;
        for (j = 0; j < l->n; j++) plan.slot[l->slot[j]].integer = l->integer[j];
    }
    return 1;
}

static int apply_events(long k) {
    int i;
    for (i = 0; i < plan.n_events; i++)
        if (plan.event[i].step == k &&
            !set_value(&plan.fmu[plan.event[i].fmu], &plan.event[i].v, "an event", k))
            return 0;
    return 1;
}

static int write_row(FILE *out, long k) {
    int i;
    if (fprintf(out, "%ld", k) < 0) return 0;
    for (i = 0; i < plan.n_record; i++) {
        const Slot *s = &plan.slot[plan.record[i]];
        int n = s->kind == K_REAL ? fprintf(out, " %.17g", s->real)
                                  : fprintf(out, " %d", s->integer);
        if (n < 0) return 0;
    }
    return fputc('\n', out) != EOF;
}

static int run(FILE *out) {
    static const fmi2CallbackFunctions callbacks = {host_logger, calloc, free, NULL, NULL};
    int i;
    long k;
    for (i = 0; i < plan.n_fmus; i++) {
        Fmu *f = &plan.fmu[i];
        if (!load_api(f)) return 0;
        f->comp = f->instantiate(f->name, fmi2CoSimulation, f->guid, f->resources, &callbacks,
                                 fmi2False, fmi2True);
        if (!f->comp) {
            fprintf(stderr, "host: %s: fmi2Instantiate failed\n", f->name);
            return 0;
        }
        if (!check(f->setupExperiment(f->comp, fmi2False, 0.0, plan.start, fmi2True,
                                      plan.stop), f, "fmi2SetupExperiment", 0))
            return 0;
    }
    for (i = 0; i < plan.n_params; i++)
        if (!set_value(&plan.fmu[plan.param[i].fmu], &plan.param[i].v, "a param", 0)) return 0;
    for (i = 0; i < plan.n_fmus; i++)
        if (!check(plan.fmu[i].enterInitializationMode(plan.fmu[i].comp), &plan.fmu[i],
                   "fmi2EnterInitializationMode", 0))
            return 0;
    for (i = 0; i < plan.n_fmus; i++)
        if (!set_inputs(&plan.fmu[i], 0) || !get_outputs(&plan.fmu[i], 0)) return 0;
    for (i = 0; i < plan.n_fmus; i++)
        if (!check(plan.fmu[i].exitInitializationMode(plan.fmu[i].comp), &plan.fmu[i],
                   "fmi2ExitInitializationMode", 0))
            return 0;
    for (i = 0; i < plan.n_fmus; i++)
        if (!get_outputs(&plan.fmu[i], 0)) return 0;

    if (fputs("# step", out) == EOF) return 0;
    for (i = 0; i < plan.n_record; i++)
        if (fprintf(out, " %s", plan.label[i]) < 0) return 0;
    if (fputc('\n', out) == EOF) return 0;

    for (k = 0; k < plan.n_steps; k++) {
        const fmi2Real t = plan.start + (double)k * plan.step;
        if (!apply_events(k)) return 0;
        if (!write_row(out, k)) {
            fprintf(stderr, "host: cannot write the trace at step %ld\n", k);
            return 0;
        }
        for (i = 0; i < plan.n_fmus; i++) {
            Fmu *f = &plan.fmu[i];
            if (!set_inputs(f, k)) return 0;
            if (!check(f->doStep(f->comp, t, plan.step, fmi2True), f, "fmi2DoStep", k))
                return 0;
            if (!get_outputs(f, k)) return 0;
        }
    }
    if (!apply_events(k)) return 0;
    if (!write_row(out, k)) {
        fprintf(stderr, "host: cannot write the trace at step %ld\n", k);
        return 0;
    }
    for (i = 0; i < plan.n_fmus; i++) {
        plan.fmu[i].terminated = 1;
        if (!check(plan.fmu[i].terminate(plan.fmu[i].comp), &plan.fmu[i], "fmi2Terminate", k))
            return 0;
    }
    return 1;
}

/* free every instance and unload the libraries. After a failure, instances not terminated yet
   are terminated first if their worst status allows it (Discard at most); after fmi2Fatal no
   further call is allowed, so that instance and its library are left alone. */
static void clean_up(void) {
    int i;
    for (i = 0; i < plan.n_fmus; i++) {
        Fmu *f = &plan.fmu[i];
        if (f->worst == fmi2Fatal) continue;
        if (f->comp) {
            if (!f->terminated && f->worst <= fmi2Discard) f->terminate(f->comp);
            f->freeInstance(f->comp);
            f->comp = NULL;
        }
        close_library(f);
    }
}

int main(int argc, char **argv) {
    FILE *out;
    int ok;
    if (argc == 2 && !strcmp(argv[1], "--version")) {
        printf("%s\n", HOST_VERSION);
        return 0;
    }
    if (argc != 3) {
        fprintf(stderr, "usage: %s PLAN TRACE\n       %s --version\n",
                argc ? argv[0] : "host", argc ? argv[0] : "host");
        return 2;
    }
    if (!read_plan(argv[1])) return 2;
    out = fopen(argv[2], "wb"); /* "\n" line ends on every platform: comparable bytes */
    if (!out) {
        fprintf(stderr, "host: cannot create %s: %s\n", argv[2], strerror(errno));
        return 2;
    }
    ok = run(out);
    clean_up();
    if (fclose(out) != 0) {
        fprintf(stderr, "host: cannot write %s\n", argv[2]);
        ok = 0;
    }
    if (ok) fprintf(stderr, "host: %ld steps, %ld rows written to %s\n", plan.n_steps,
                    plan.n_steps + 1, argv[2]);
    return ok ? 0 : 1;
}
