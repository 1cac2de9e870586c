/* me_host.c -- a small FMI Model Exchange host for the ME plant's cross-platform check
 * (tests/test_plant_me_win64.py): the same C on linux64 (.so, dlopen) and win64 (.dll,
 * LoadLibraryA, under wine), for FMI 2.0 or, compiled with -DME_HOST_FMI=3, FMI 3.0 (the
 * calls that differ: me_host_fmi.h and the two versions' start / event_iteration below).
 * Portable C99; only the FMI headers.
 *
 * The integration is fixed-step explicit RK4 over SetTime / SetContinuousStates /
 * GetDerivatives (FMI 3: GetContinuousStateDerivatives), with the events an ME host handles:
 *   instantiate (FMI 2: fmi2ModelExchange; FMI 3: fmi3InstantiateModelExchange), the
 *   experiment (FMI 2: fmi2SetupExperiment; FMI 3: EnterInitializationMode's arguments), the
 *   params, initialisation (the inputs of t = 0 set in it), the event iteration
 *   (fmi2NewDiscreteStates / fmi3UpdateDiscreteStates until no new one is needed),
 *   continuous-time mode;
 *   for k = 0 .. N-1:
 *     one RK4 step from t = k h to t1 = (k + 1) h (stage times t, t + h/2, t + h/2, t + h);
 *     SetTime(t1), the states, CompletedIntegratorStep;
 *     an event at t1 when a time event is due (t1 >= nextEventTime - 1e-9 h), an event
 *       indicator changed sign (z > 0 to z <= 0 or back, FMI 2's definition of a state
 *       event; both versions test it so), the FMU asked for one, or inputs change at t1
 *       (set in event mode, before the event iteration); the states are read back after it;
 *     every RECORD_EVERY steps a trace row of the recorded Reals.
 * The state event is taken at the step's end (no location): the check compares two
 * platforms running the same algorithm, not a solver's accuracy.
 *
 * Usage:  me_host PLAN TRACE
 * Plan lines (blank-separated; '#' starts a comment line):
 *   fmu TOKEN RESOURCE LIBRARY(rest of the line)   TOKEN: the GUID / instantiationToken;
 *                              RESOURCE: FMI 2 the resources' URI, FMI 3 their folder's path
 *   sizes N_STATES N_INDICATORS
 *   experiment STEP N_STEPS RECORD_EVERY
 *   param KIND VR VALUE        KIND R (VALUE "b:" + 16 hex digits of the binary64), I (an
 *                              Integer, FMI 3 Int32) or E (an Enumeration: FMI 3 Int64)
 *   input STEP VR VALUE        a Real input, from t = STEP h on (VALUE as for R)
 *   record VR LABEL            one trace column (a Real)
 * Trace: a '#' header line, then one line per recorded step: the step number and the
 * values ("%.17g": reads back to the same double). Exit 1 when an FMI call fails (its
 * status is not OK), 2 on bad usage or plan.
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

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "me_host_fmi.h"

#define MAX_STATES 64
#define MAX_ITEMS 512
#define MAX_LINE 8192

typedef char function_pointer_size_check[sizeof(void (*)(void)) == sizeof(void *) ? 1 : -1];

static void die(int code, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "me_host: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n");
    va_end(ap);
    exit(code);
}

/* ---- the plan ---- */
typedef struct { int step; ValueReference vr; Real value; } Input;
typedef struct { char kind; ValueReference vr; Real r; int i; } Param;

static char guid[MAX_LINE], resource[MAX_LINE], library[MAX_LINE];
static int nx = -1, nz = -1, n_steps = -1, record_every = 1;
static double h = 0.0;
static Param params[MAX_ITEMS];
static Input inputs[MAX_ITEMS];
static ValueReference record_vr[MAX_ITEMS];
static char record_label[MAX_ITEMS][64];
static int n_params, n_inputs, n_record;

static double real_value(const char *text, int line) {
    unsigned long long bits;
    double x;
    char *end;
    if (strncmp(text, "b:", 2) != 0 || strlen(text) != 18)
        die(2, "plan line %d: a Real is b: and 16 hex digits, not '%s'", line, text);
    bits = strtoull(text + 2, &end, 16);
    if (*end) die(2, "plan line %d: bad hex digits in '%s'", line, text);
    memcpy(&x, &bits, sizeof x);
    return x;
}

static void read_plan(const char *path) {
    char buf[MAX_LINE], a[MAX_LINE], b[MAX_LINE], c[MAX_LINE];
    FILE *f = fopen(path, "r");
    int line = 0;
    if (!f) die(2, "cannot open plan %s", path);
    while (fgets(buf, sizeof buf, f)) {
        char word[32];
        int at = 0;
        line++;
        buf[strcspn(buf, "\r\n")] = '\0';
        if (buf[0] == '#' || sscanf(buf, "%31s%n", word, &at) != 1) continue;
        if (strcmp(word, "fmu") == 0) {
            int rest = 0;
            if (sscanf(buf + at, "%s %s %n", guid, resource, &rest) != 2 || !buf[at + rest])
                die(2, "plan line %d: fmu GUID RESOURCE_URI LIBRARY", line);
            strcpy(library, buf + at + rest);
        } else if (strcmp(word, "sizes") == 0) {
            if (sscanf(buf + at, "%d %d", &nx, &nz) != 2 || nx < 0 || nx > MAX_STATES ||
                nz < 0 || nz > MAX_STATES)
                die(2, "plan line %d: sizes N_STATES N_INDICATORS (each <= %d)", line,
                    MAX_STATES);
        } else if (strcmp(word, "experiment") == 0) {
            if (sscanf(buf + at, "%s %d %d", a, &n_steps, &record_every) != 3 ||
                n_steps < 1 || record_every < 1)
                die(2, "plan line %d: experiment STEP N_STEPS RECORD_EVERY", line);
            h = real_value(a, line);
        } else if (strcmp(word, "param") == 0) {
            Param *p = &params[n_params];
            if (n_params == MAX_ITEMS || sscanf(buf + at, "%s %u %s", a, &p->vr, b) != 3 ||
                !strchr("RIE", a[0]) || a[1])
                die(2, "plan line %d: param R|I|E VR VALUE (at most %d)", line, MAX_ITEMS);
            p->kind = a[0];
            if (p->kind == 'R') p->r = real_value(b, line);
            else p->i = atoi(b);
            n_params++;
        } else if (strcmp(word, "input") == 0) {
            Input *in = &inputs[n_inputs];
            if (n_inputs == MAX_ITEMS ||
                sscanf(buf + at, "%d %u %s", &in->step, &in->vr, c) != 3 ||
                (n_inputs && in->step < inputs[n_inputs - 1].step))
                die(2, "plan line %d: input STEP VR VALUE (steps in order)", line);
            in->value = real_value(c, line);
            n_inputs++;
        } else if (strcmp(word, "record") == 0) {
            if (n_record == MAX_ITEMS ||
                sscanf(buf + at, "%u %63s", &record_vr[n_record], record_label[n_record]) != 2)
                die(2, "plan line %d: record VR LABEL", line);
            n_record++;
        } else {
            die(2, "plan line %d: unknown line '%s'", line, word);
        }
    }
    fclose(f);
    if (!guid[0] || nx < 0 || n_steps < 0) die(2, "plan %s: fmu, sizes and experiment needed", path);
}

/* ---- the library ---- */
#define DECLARE(var, name) static ME_TYPE(name) *var;
ME_CALLS(DECLARE)

static void *symbol(void *lib, const char *name) {
#ifdef _WIN32
    FARPROC p = GetProcAddress((HMODULE)lib, name);
    void *v;
    memcpy(&v, &p, sizeof v);
#else
    void *v = dlsym(lib, name);
#endif
    if (!v) die(2, "%s: no symbol %s", library, name);
    return v;
}

#define LOAD(var, name) memcpy(&var, (void *[]){symbol(lib, ME_SYMBOL(name))}, sizeof(void *));

static void load(void) {
#ifdef _WIN32
    void *lib = (void *)LoadLibraryA(library);
#else
    void *lib = dlopen(library, RTLD_NOW | RTLD_LOCAL);
#endif
    if (!lib) die(2, "cannot load %s", library);
    ME_CALLS(LOAD)
}

#define CHECK(call) \
    do { if ((call) != FMI_OK) die(1, "%s failed at t = %.17g", #call, t); } while (0)

static Instance c;
static double t, next_time;
static int next_defined;

/* ---- the calls of another shape in each version ---- */
#if ME_HOST_FMI == 3
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message) {
    (void)env;
    fprintf(stderr, "[plant] %d %s: %s\n", (int)status, category, message);
}

static void start(void) {    /* the experiment: fmi3EnterInitializationMode's arguments */
    c = instantiate("plant", guid, resource, fmi3False, fmi3False, NULL, logger);
    if (!c) die(1, "fmi3InstantiateModelExchange failed");
}

static void event_iteration(void) {
    fmi3Boolean again = fmi3True, stop, nominals_changed, values_changed, defined;
    while (again) {
        CHECK(update_discrete_states(c, &again, &stop, &nominals_changed, &values_changed,
                                     &defined, &next_time));
        if (stop) die(1, "the FMU terminated the run at t = %.17g", t);
    }
    next_defined = defined == fmi3True;
}
#else
static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "[%s] %d %s: %s\n", instance, (int)status, category, message);
}

static void start(void) {
    static const fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    c = instantiate("plant", fmi2ModelExchange, guid, resource, &cb, fmi2False, fmi2False);
    if (!c) die(1, "fmi2Instantiate failed");
    CHECK(setup_experiment(c, fmi2False, 0.0, 0.0, fmi2True, h * n_steps));
}

static void event_iteration(void) {
    fmi2EventInfo info;
    info.newDiscreteStatesNeeded = fmi2True;
    while (info.newDiscreteStatesNeeded) {
        CHECK(update_discrete_states(c, &info));
        if (info.terminateSimulation) die(1, "the FMU terminated the run at t = %.17g", t);
    }
    next_defined = info.nextEventTimeDefined == fmi2True;
    next_time = info.nextEventTime;
}
#endif

/* ---- the run ---- */
static void set_inputs_of_step(int step, int *next_input) {
    for (; *next_input < n_inputs && inputs[*next_input].step == step; ++*next_input)
        CHECK(set_real(c, &inputs[*next_input].vr, 1, &inputs[*next_input].value
                       AND_N_VALUES(1)));
}

static void set_param(const Param *p) {
    Integer i = p->i;
    Enumeration e = p->i;
    if (p->kind == 'R') CHECK(set_real(c, &p->vr, 1, &p->r AND_N_VALUES(1)));
    else if (p->kind == 'I') CHECK(set_integer(c, &p->vr, 1, &i AND_N_VALUES(1)));
    else CHECK(set_enumeration(c, &p->vr, 1, &e AND_N_VALUES(1)));
}

static void derivatives(double time, const double x[], double dx[]) {
    CHECK(set_time(c, time));
    CHECK(set_states(c, x, (size_t)nx));
    CHECK(get_derivatives(c, dx, (size_t)nx));
}

int main(int argc, char **argv) {
    double x[MAX_STATES], z[MAX_STATES], z_prev[MAX_STATES];
    Real values[MAX_ITEMS];
    FILE *trace;
    int k, j, m, next_input = 0;
    if (argc != 3) die(2, "usage: me_host PLAN TRACE");
    read_plan(argv[1]);
    load();
    t = 0.0;
    start();
    for (j = 0; j < n_params; j++) set_param(&params[j]);
    CHECK(enter_initialization(c AND_EXPERIMENT(0.0, h * n_steps)));
    set_inputs_of_step(0, &next_input);
    CHECK(exit_initialization(c));
    event_iteration();
    CHECK(enter_continuous_time_mode(c));
    CHECK(get_states(c, x, (size_t)nx));
    CHECK(get_indicators(c, z_prev, (size_t)nz));
    trace = fopen(argv[2], "w");
    if (!trace) die(2, "cannot write %s", argv[2]);
    fprintf(trace, "# step");
    for (j = 0; j < n_record; j++) fprintf(trace, " %s", record_label[j]);
    fprintf(trace, "\n");
    for (k = 0; k < n_steps; k++) {
        double k1[MAX_STATES], k2[MAX_STATES], k3[MAX_STATES], k4[MAX_STATES],
            y[MAX_STATES], t1 = (k + 1) * h;
        Boolean enter = FMI_FALSE, stop = FMI_FALSE;
        int event = next_input < n_inputs && inputs[next_input].step == k + 1;
        derivatives(t, x, k1);
        for (m = 0; m < nx; m++) y[m] = x[m] + (h / 2) * k1[m];
        derivatives(t + h / 2, y, k2);
        for (m = 0; m < nx; m++) y[m] = x[m] + (h / 2) * k2[m];
        derivatives(t + h / 2, y, k3);
        for (m = 0; m < nx; m++) y[m] = x[m] + h * k3[m];
        derivatives(t + h, y, k4);
        for (m = 0; m < nx; m++) x[m] = x[m] + (h / 6) * (k1[m] + 2 * k2[m] + 2 * k3[m] + k4[m]);
        t = t1;
        CHECK(set_time(c, t));
        CHECK(set_states(c, x, (size_t)nx));
        CHECK(completed_integrator_step(c, FMI_TRUE, &enter, &stop));
        if (stop) die(1, "the FMU terminated the run at t = %.17g", t);
        CHECK(get_indicators(c, z, (size_t)nz));
        for (m = 0; m < nz; m++)
            if ((z_prev[m] > 0) != (z[m] > 0)) event = 1;
        if (event || enter || (next_defined && t >= next_time - 1e-9 * h)) {
            CHECK(enter_event_mode(c));
            set_inputs_of_step(k + 1, &next_input);
            event_iteration();
            CHECK(enter_continuous_time_mode(c));
            CHECK(get_states(c, x, (size_t)nx));
            CHECK(get_indicators(c, z, (size_t)nz));
        }
        memcpy(z_prev, z, sizeof z);
        if ((k + 1) % record_every == 0) {
            CHECK(get_real(c, record_vr, (size_t)n_record, values AND_N_VALUES((size_t)n_record)));
            fprintf(trace, "%d", k + 1);
            for (j = 0; j < n_record; j++) fprintf(trace, " %.17g", values[j]);
            fprintf(trace, "\n");
        }
    }
    fclose(trace);
    CHECK(terminate(c));
    free_instance(c);
    return 0;
}
