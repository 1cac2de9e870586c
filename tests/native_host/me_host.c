/* me_host.c -- a small FMI 2.0 Model Exchange host for the ME plant's cross-platform check
 * (tests/test_plant_me_win64.py): the same C on linux64 (.so, dlopen) and win64 (.dll,
 * LoadLibraryA, under wine). Portable C99; only the FMI 2 headers.
 *
 * The integration is fixed-step explicit RK4 over fmi2SetTime / fmi2SetContinuousStates /
 * fmi2GetDerivatives, with the events an FMI 2 ME host handles:
 *   instantiate (fmi2ModelExchange), fmi2SetupExperiment, the params, initialisation (the
 *   inputs of t = 0 set in it), the event iteration (fmi2NewDiscreteStates until no new one
 *   is needed), continuous-time mode;
 *   for k = 0 .. N-1:
 *     one RK4 step from t = k h to t1 = (k + 1) h (stage times t, t + h/2, t + h/2, t + h);
 *     fmi2SetTime(t1), the states, fmi2CompletedIntegratorStep;
 *     an event at t1 when a time event is due (t1 >= nextEventTime - 1e-9 h), an event
 *       indicator changed sign (as FMI 2 defines a state event: z > 0 to z <= 0 or back),
 *       the FMU asked for one, or inputs change at t1 (set in event mode, before the event
 *       iteration); the states are read back after it;
 *     every RECORD_EVERY steps a trace row of the recorded Reals.
 * The state event is taken at the step's end (no location): the check compares two
 * platforms running the same algorithm, not a solver's accuracy.
 *
 * Usage:  me_host PLAN TRACE
 * Plan lines (blank-separated; '#' starts a comment line):
 *   fmu GUID RESOURCE_URI LIBRARY_PATH(rest of the line)
 *   sizes N_STATES N_INDICATORS
 *   experiment STEP N_STEPS RECORD_EVERY
 *   param KIND VR VALUE        KIND R (VALUE "b:" + 16 hex digits of the binary64) or I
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

#include "fmi2FunctionTypes.h"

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
typedef struct { int step; unsigned vr; double value; } Input;
typedef struct { char kind; unsigned vr; double r; int i; } Param;

static char guid[MAX_LINE], resource[MAX_LINE], library[MAX_LINE];
static int nx = -1, nz = -1, n_steps = -1, record_every = 1;
static double h = 0.0;
static Param params[MAX_ITEMS];
static Input inputs[MAX_ITEMS];
static unsigned record_vr[MAX_ITEMS];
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
                (a[0] != 'R' && a[0] != 'I') || a[1])
                die(2, "plan line %d: param R|I VR VALUE (at most %d)", line, MAX_ITEMS);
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
#define API(name) static fmi2##name##TYPE *name
API(Instantiate); API(SetupExperiment); API(EnterInitializationMode);
API(ExitInitializationMode); API(SetReal); API(SetInteger); API(GetReal);
API(NewDiscreteStates); API(EnterEventMode); API(EnterContinuousTimeMode); API(SetTime);
API(SetContinuousStates); API(GetContinuousStates); API(GetDerivatives);
API(GetEventIndicators); API(CompletedIntegratorStep); API(Terminate); API(FreeInstance);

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

#define LOAD(name) memcpy(&name, (void *[]){symbol(lib, "fmi2" #name)}, sizeof(void *))

static void load(void) {
#ifdef _WIN32
    void *lib = (void *)LoadLibraryA(library);
#else
    void *lib = dlopen(library, RTLD_NOW | RTLD_LOCAL);
#endif
    if (!lib) die(2, "cannot load %s", library);
    LOAD(Instantiate); LOAD(SetupExperiment); LOAD(EnterInitializationMode);
    LOAD(ExitInitializationMode); LOAD(SetReal); LOAD(SetInteger); LOAD(GetReal);
    LOAD(NewDiscreteStates); LOAD(EnterEventMode); LOAD(EnterContinuousTimeMode);
    LOAD(SetTime); LOAD(SetContinuousStates); LOAD(GetContinuousStates);
    LOAD(GetDerivatives); LOAD(GetEventIndicators); LOAD(CompletedIntegratorStep);
    LOAD(Terminate); LOAD(FreeInstance);
}

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "[%s] %d %s: %s\n", instance, (int)status, category, message);
}

#define CHECK(call) \
    do { if ((call) != fmi2OK) die(1, "%s failed at t = %.17g", #call, t); } while (0)

/* ---- the run ---- */
static fmi2Component c;
static double t, next_time;
static int next_defined;

static void event_iteration(void) {
    fmi2EventInfo info;
    info.newDiscreteStatesNeeded = fmi2True;
    while (info.newDiscreteStatesNeeded) {
        CHECK(NewDiscreteStates(c, &info));
        if (info.terminateSimulation) die(1, "the FMU terminated the run at t = %.17g", t);
    }
    next_defined = info.nextEventTimeDefined == fmi2True;
    next_time = info.nextEventTime;
}

static void derivatives(double time, const double x[], double dx[]) {
    CHECK(SetTime(c, time));
    CHECK(SetContinuousStates(c, x, (size_t)nx));
    CHECK(GetDerivatives(c, dx, (size_t)nx));
}

int main(int argc, char **argv) {
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    double x[MAX_STATES], z[MAX_STATES], z_prev[MAX_STATES], values[MAX_ITEMS];
    FILE *trace;
    int k, j, m, next_input = 0;
    if (argc != 3) die(2, "usage: me_host PLAN TRACE");
    read_plan(argv[1]);
    load();
    c = Instantiate("plant", fmi2ModelExchange, guid, resource, &cb, fmi2False, fmi2False);
    if (!c) die(1, "fmi2Instantiate failed");
    t = 0.0;
    CHECK(SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, h * n_steps));
    for (j = 0; j < n_params; j++) {
        if (params[j].kind == 'R') CHECK(SetReal(c, &params[j].vr, 1, &params[j].r));
        else CHECK(SetInteger(c, &params[j].vr, 1, &params[j].i));
    }
    CHECK(EnterInitializationMode(c));
    for (; next_input < n_inputs && inputs[next_input].step == 0; next_input++)
        CHECK(SetReal(c, &inputs[next_input].vr, 1, &inputs[next_input].value));
    CHECK(ExitInitializationMode(c));
    event_iteration();
    CHECK(EnterContinuousTimeMode(c));
    CHECK(GetContinuousStates(c, x, (size_t)nx));
    CHECK(GetEventIndicators(c, z_prev, (size_t)nz));
    trace = fopen(argv[2], "w");
    if (!trace) die(2, "cannot write %s", argv[2]);
    fprintf(trace, "# step");
    for (j = 0; j < n_record; j++) fprintf(trace, " %s", record_label[j]);
    fprintf(trace, "\n");
    for (k = 0; k < n_steps; k++) {
        double k1[MAX_STATES], k2[MAX_STATES], k3[MAX_STATES], k4[MAX_STATES],
            y[MAX_STATES], t1 = (k + 1) * h;
        fmi2Boolean enter = fmi2False, stop = fmi2False;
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
        CHECK(SetTime(c, t));
        CHECK(SetContinuousStates(c, x, (size_t)nx));
        CHECK(CompletedIntegratorStep(c, fmi2True, &enter, &stop));
        if (stop) die(1, "the FMU terminated the run at t = %.17g", t);
        CHECK(GetEventIndicators(c, z, (size_t)nz));
        for (m = 0; m < nz; m++)
            if ((z_prev[m] > 0) != (z[m] > 0)) event = 1;
        if (event || enter || (next_defined && t >= next_time - 1e-9 * h)) {
            CHECK(EnterEventMode(c));
            for (; next_input < n_inputs && inputs[next_input].step == k + 1; next_input++)
                CHECK(SetReal(c, &inputs[next_input].vr, 1, &inputs[next_input].value));
            event_iteration();
            CHECK(EnterContinuousTimeMode(c));
            CHECK(GetContinuousStates(c, x, (size_t)nx));
            CHECK(GetEventIndicators(c, z, (size_t)nz));
        }
        memcpy(z_prev, z, sizeof z);
        if ((k + 1) % record_every == 0) {
            CHECK(GetReal(c, record_vr, (size_t)n_record, values));
            fprintf(trace, "%d", k + 1);
            for (j = 0; j < n_record; j++) fprintf(trace, " %.17g", values[j]);
            fprintf(trace, "\n");
        }
    }
    fclose(trace);
    CHECK(Terminate(c));
    FreeInstance(c);
    return 0;
}
