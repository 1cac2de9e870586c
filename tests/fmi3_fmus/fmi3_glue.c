/*
 * The FMI 3.0 co-simulation functions, written once for the test models of this folder
 * (see model.h for what a model file supplies). Co-simulation only, without event mode,
 * intermediate update, FMU state, derivatives or clocks: the functions of those parts are
 * exported as the standard requires and refuse with fmi3Error and a log message.
 *
 * Checked and reported (fmi3Error, category logStatusError): an instantiation token that is
 * not this FMU's, unknown value references, a function whose type is not the variable's,
 * arrays (nValues != nValueReferences: every variable is a scalar), setting time or an
 * output (one with initial="exact" may be set before the first step), a fixed parameter after initialisation, a call in the wrong state, a communication
 * point that is not where the FMU is, a non-positive step, a step after the FMU asked to
 * terminate. A set call is all or nothing.
 */
#define FMI3_GLUE_TABLES
#include "model.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void say(Instance *m, fmi3Status status, const char *category, const char *fmt,
                va_list ap) {
    char msg[512];
    if (!m || !m->log) return;
    vsnprintf(msg, sizeof msg, fmt, ap);
    m->log(m->env, status, category, msg);
}

void fmu_error(Instance *m, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    say(m, fmi3Error, "logStatusError", fmt, ap);
    va_end(ap);
}

void fmu_event(Instance *m, const char *fmt, ...) {
    va_list ap;
    if (!m || !m->logging) return;
    va_start(ap, fmt);
    say(m, fmi3OK, "logEvents", fmt, ap);
    va_end(ap);
}

static char *copy_string(const char *s) {
    size_t n = strlen(s) + 1;
    char *c = malloc(n);
    if (c) memcpy(c, s, n);
    return c;
}

static fmi3Byte *copy_bytes(const fmi3Byte *b, size_t n) {
    fmi3Byte *c = malloc(n ? n : 1);
    if (c && n) memcpy(c, b, n);
    return c;
}

static void free_values(Instance *m) {
    int j;
    for (j = 0; j < N_STRING; j++) { free(m->str[j]); m->str[j] = NULL; }
    for (j = 0; j < N_BINARY; j++) { free(m->bin[j]); m->bin[j] = NULL; m->bin_size[j] = 0; }
}

/* start values of every variable, a zeroed model state; 0 ok, -1 out of memory */
static int set_start(Instance *m) {
    int j;
    memcpy(m->f32, START_FLOAT32, sizeof m->f32);
    memcpy(m->f64, START_FLOAT64, sizeof m->f64);
    memcpy(m->i8, START_INT8, sizeof m->i8);
    memcpy(m->u8, START_UINT8, sizeof m->u8);
    memcpy(m->i16, START_INT16, sizeof m->i16);
    memcpy(m->u16, START_UINT16, sizeof m->u16);
    memcpy(m->i32, START_INT32, sizeof m->i32);
    memcpy(m->u32, START_UINT32, sizeof m->u32);
    memcpy(m->i64, START_INT64, sizeof m->i64);
    memcpy(m->u64, START_UINT64, sizeof m->u64);
    memcpy(m->b, START_BOOLEAN, sizeof m->b);
    for (j = 0; j < N_STRING; j++)
        if (!(m->str[j] = copy_string(START_STRING[j]))) return -1;
    for (j = 0; j < N_BINARY; j++) {
        m->bin_size[j] = START_BINARY_SIZE[j];
        if (!(m->bin[j] = copy_bytes((const fmi3Byte *)START_BINARY[j], m->bin_size[j])))
            return -1;
    }
    memset(m->state, 0, model_state_size() ? model_state_size() : 1);
    m->time = 0.0;
    m->stop_requested = 0;
    m->mode = S_INSTANTIATED;
    return 0;
}

static const char *const TYPE_NAMES[] = {"Float32", "Float64", "Int8", "UInt8", "Int16",
                                         "UInt16", "Int32", "UInt32", "Int64", "UInt64",
                                         "Boolean", "String", "Binary"};
static const char *const MODE_NAMES[] = {"Instantiated", "Initialization Mode", "Step Mode",
                                         "Terminated", "the error state"};

/* may m call function fn in its mode? mask: bit per Mode */
static int allowed(Instance *m, const char *fn, unsigned mask) {
    if (!m) return 0;
    if (mask & (1u << m->mode)) return 1;
    fmu_error(m, "%s: not allowed in %s", fn, MODE_NAMES[m->mode]);
    return 0;
}
#define IN(mode) (1u << (mode))
#define ANY_BUT_ERROR (IN(S_INSTANTIATED) | IN(S_INITIALIZATION) | IN(S_STEP) | IN(S_TERMINATED))

/* 0 when every value reference names a scalar of this type that may be read (set = 0) or
 * written now (set = 1) */
static int check_access(Instance *m, const char *fn, const fmi3ValueReference vr[], size_t nvr,
                        size_t nValues, int type, int set) {
    size_t j;
    if (!allowed(m, fn, set ? (IN(S_INSTANTIATED) | IN(S_INITIALIZATION) | IN(S_STEP))
                            : ANY_BUT_ERROR))
        return -1;
    if (nValues != nvr) {
        fmu_error(m, "%s: %zu values for %zu value references (all variables are scalars)", fn,
                  nValues, nvr);
        return -1;
    }
    for (j = 0; j < nvr; j++) {
        const VarInfo *v;
        if (vr[j] >= N_VARS) {
            fmu_error(m, "%s: unknown value reference %u", fn, (unsigned)vr[j]);
            return -1;
        }
        v = &VARS[vr[j]];
        if (v->type != type) {
            fmu_error(m, "%s: %s (value reference %u) is a %s", fn, v->name, (unsigned)vr[j],
                      TYPE_NAMES[v->type]);
            return -1;
        }
        if (!set) continue;
        if (v->causality == C_OUTPUT && v->initial == I_EXACT && m->mode != S_STEP)
            continue; /* an output's start value may be set before the first step */
        if (v->causality == C_OUTPUT || v->causality == C_INDEPENDENT ||
            v->causality == C_LOCAL) {
            fmu_error(m, "%s: %s (value reference %u) cannot be set%s", fn, v->name,
                      (unsigned)vr[j], v->causality == C_OUTPUT && v->initial == I_EXACT
                      ? " after initialization" : ": it is not an input or a parameter");
            return -1;
        }
        if (m->mode == S_STEP && v->causality == C_PARAMETER && v->variability == V_FIXED) {
            fmu_error(m, "%s: %s is a fixed parameter; it cannot be set after initialization",
                      fn, v->name);
            return -1;
        }
    }
    return 0;
}

/* ---- common functions ------------------------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                               size_t nCategories, const fmi3String categories[]) {
    Instance *m = instance;
    size_t j;
    if (!allowed(m, "fmi3SetDebugLogging", ANY_BUT_ERROR)) return fmi3Error;
    for (j = 0; j < nCategories; j++) {
        if (!categories[j] || (strcmp(categories[j], "logEvents") != 0 &&
                               strcmp(categories[j], "logStatusError") != 0)) {
            fmu_error(m, "fmi3SetDebugLogging: unknown log category %s",
                      categories[j] ? categories[j] : "(null)");
            return fmi3Error;
        }
    }
    m->logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance probe, *m;
    (void)resourcePath; (void)visible; (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    memset(&probe, 0, sizeof probe);
    probe.env = instanceEnvironment;
    probe.log = logMessage;
    snprintf(probe.name, sizeof probe.name, "%s", instanceName ? instanceName : "");
    if (!instantiationToken || strcmp(instantiationToken, MODEL_GUID) != 0) {
        fmu_error(&probe, "fmi3InstantiateCoSimulation: instantiation token %s is not this "
                  "FMU's (%s)", instantiationToken ? instantiationToken : "(null)", MODEL_GUID);
        return NULL;
    }
    if (eventModeUsed) {
        fmu_error(&probe, "fmi3InstantiateCoSimulation: this FMU has no event mode "
                  "(hasEventMode=\"false\"); instantiate it with eventModeUsed = false");
        return NULL;
    }
    if (nRequiredIntermediateVariables) {
        fmu_error(&probe, "fmi3InstantiateCoSimulation: no intermediate variable access");
        return NULL;
    }
    m = calloc(1, sizeof *m);
    if (!m) return NULL;
    *m = probe;
    m->logging = loggingOn;
    m->early_return_allowed = earlyReturnAllowed;
    m->state = calloc(1, model_state_size() ? model_state_size() : 1);
    if (!m->state || set_start(m)) {
        fmu_error(&probe, "fmi3InstantiateCoSimulation: out of memory");
        free_values(m);
        free(m->state);
        free(m);
        return NULL;
    }
    return m;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    Instance probe;
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    memset(&probe, 0, sizeof probe);
    probe.env = instanceEnvironment;
    probe.log = logMessage;
    (void)instanceName;
    fmu_error(&probe, "fmi3InstantiateModelExchange: this is a co-simulation FMU only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    Instance probe;
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    memset(&probe, 0, sizeof probe);
    probe.env = instanceEnvironment;
    probe.log = logMessage;
    fmu_error(&probe, "fmi3InstantiateScheduledExecution: this is a co-simulation FMU only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    Instance *m = instance;
    if (!m) return;
    free_values(m);
    free(m->state);
    free(m);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance *m = instance;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (!allowed(m, "fmi3EnterInitializationMode", IN(S_INSTANTIATED))) return fmi3Error;
    if (!isfinite(startTime)) {
        fmu_error(m, "fmi3EnterInitializationMode: start time %g is not finite", startTime);
        return fmi3Error;
    }
    m->time = startTime;
    m->mode = S_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Instance *m = instance;
    if (!allowed(m, "fmi3ExitInitializationMode", IN(S_INITIALIZATION))) return fmi3Error;
    if (model_exit_initialization(m)) {
        m->mode = S_ERROR;
        return fmi3Error;
    }
    m->mode = S_STEP;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    fmu_error(instance, "fmi3EnterEventMode: this FMU has no event mode");
    return fmi3Error;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    Instance *m = instance;
    if (!allowed(m, "fmi3Terminate", IN(S_STEP))) return fmi3Error;
    m->mode = S_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    Instance *m = instance;
    if (!m) return fmi3Error;
    free_values(m);
    if (set_start(m)) {
        fmu_error(m, "fmi3Reset: out of memory");
        m->mode = S_ERROR;
        return fmi3Error;
    }
    return fmi3OK;
}

/* ---- getting and setting values -------------------------------------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    Instance *m = instance;
    size_t j;
    if (check_access(m, "fmi3GetFloat64", valueReferences, nValueReferences, nValues,
                     T_FLOAT64, 0))
        return fmi3Error;
    for (j = 0; j < nValueReferences; j++) {
        const VarInfo *v = &VARS[valueReferences[j]];
        values[j] = v->causality == C_INDEPENDENT ? m->time : m->f64[v->index];
    }
    return fmi3OK;
}

#define ACCESS(T, TAG, FIELD)                                                                 \
    fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                          size_t nValueReferences, fmi3##T values[], size_t nValues) {       \
        Instance *m = instance;                                                              \
        size_t j;                                                                            \
        if (check_access(m, "fmi3Get" #T, valueReferences, nValueReferences, nValues, TAG,   \
                         0))                                                                 \
            return fmi3Error;                                                                \
        for (j = 0; j < nValueReferences; j++)                                               \
            values[j] = m->FIELD[VARS[valueReferences[j]].index];                            \
        return fmi3OK;                                                                       \
    }                                                                                        \
    fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                          size_t nValueReferences, const fmi3##T values[], size_t nValues) { \
        Instance *m = instance;                                                              \
        size_t j;                                                                            \
        if (check_access(m, "fmi3Set" #T, valueReferences, nValueReferences, nValues, TAG,   \
                         1))                                                                 \
            return fmi3Error;                                                                \
        for (j = 0; j < nValueReferences; j++)                                               \
            m->FIELD[VARS[valueReferences[j]].index] = values[j];                            \
        model_inputs_changed(m);                                                             \
        return fmi3OK;                                                                       \
    }

ACCESS(Float32, T_FLOAT32, f32)
ACCESS(Int8, T_INT8, i8)
ACCESS(UInt8, T_UINT8, u8)
ACCESS(Int16, T_INT16, i16)
ACCESS(UInt16, T_UINT16, u16)
ACCESS(Int32, T_INT32, i32)
ACCESS(UInt32, T_UINT32, u32)
ACCESS(Int64, T_INT64, i64)
ACCESS(UInt64, T_UINT64, u64)
ACCESS(Boolean, T_BOOLEAN, b)

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    Instance *m = instance;
    size_t j;
    if (check_access(m, "fmi3SetFloat64", valueReferences, nValueReferences, nValues,
                     T_FLOAT64, 1))
        return fmi3Error;
    for (j = 0; j < nValueReferences; j++) m->f64[VARS[valueReferences[j]].index] = values[j];
    model_inputs_changed(m);
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, fmi3String values[], size_t nValues) {
    Instance *m = instance;
    size_t j;
    if (check_access(m, "fmi3GetString", valueReferences, nValueReferences, nValues,
                     T_STRING, 0))
        return fmi3Error;
    for (j = 0; j < nValueReferences; j++) values[j] = m->str[VARS[valueReferences[j]].index];
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const fmi3String values[], size_t nValues) {
    Instance *m = instance;
    size_t j;
    char *copies[N_STRING + 1];
    if (check_access(m, "fmi3SetString", valueReferences, nValueReferences, nValues,
                     T_STRING, 1))
        return fmi3Error;
    if (nValueReferences > N_STRING) {
        fmu_error(m, "fmi3SetString: %zu values for %d String variables", nValueReferences,
                  N_STRING);
        return fmi3Error;
    }
    for (j = 0; j < nValueReferences; j++) {
        if (!values[j] || !(copies[j] = copy_string(values[j]))) {
            fmu_error(m, "fmi3SetString: %s", values[j] ? "out of memory" : "a NULL string");
            while (j > 0) free(copies[--j]);
            return fmi3Error;
        }
    }
    for (j = 0; j < nValueReferences; j++) {
        int ix = VARS[valueReferences[j]].index;
        free(m->str[ix]);
        m->str[ix] = copies[j];
    }
    model_inputs_changed(m);
    return fmi3OK;
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) {
    Instance *m = instance;
    size_t j;
    if (check_access(m, "fmi3GetBinary", valueReferences, nValueReferences, nValues,
                     T_BINARY, 0))
        return fmi3Error;
    for (j = 0; j < nValueReferences; j++) {
        int ix = VARS[valueReferences[j]].index;
        valueSizes[j] = m->bin_size[ix];
        values[j] = m->bin[ix];
    }
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    Instance *m = instance;
    size_t j;
    fmi3Byte *copies[N_BINARY + 1];
    if (check_access(m, "fmi3SetBinary", valueReferences, nValueReferences, nValues,
                     T_BINARY, 1))
        return fmi3Error;
    if (nValueReferences > N_BINARY) {
        fmu_error(m, "fmi3SetBinary: %zu values for %d Binary variables", nValueReferences,
                  N_BINARY);
        return fmi3Error;
    }
    for (j = 0; j < nValueReferences; j++) {
        if ((!values[j] && valueSizes[j]) || !(copies[j] = copy_bytes(values[j], valueSizes[j]))) {
            fmu_error(m, "fmi3SetBinary: %s", values[j] ? "out of memory" : "a NULL value");
            while (j > 0) free(copies[--j]);
            return fmi3Error;
        }
    }
    for (j = 0; j < nValueReferences; j++) {
        int ix = VARS[valueReferences[j]].index;
        free(m->bin[ix]);
        m->bin[ix] = copies[j];
        m->bin_size[ix] = valueSizes[j];
    }
    model_inputs_changed(m);
    return fmi3OK;
}

/* ---- co-simulation --------------------------------------------------------------------- */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *m = instance;
    double t = currentCommunicationPoint, h = communicationStepSize;
    Step s;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(m, "fmi3DoStep", IN(S_STEP))) return fmi3Error;
    if (m->stop_requested) {
        fmu_error(m, "fmi3DoStep: the FMU asked to terminate the simulation at t = %.17g",
                  m->time);
        return fmi3Error;
    }
    if (!(h > 0.0) || !isfinite(h)) {
        fmu_error(m, "fmi3DoStep: the communication step size %g is not positive", h);
        return fmi3Error;
    }
    /* the importer's sum of steps and the FMU's may differ in the last bits */
    if (!(fabs(t - m->time) <= 1e-9 * (1.0 + fabs(t)))) {
        fmu_error(m, "fmi3DoStep: the communication point %.17g is not where the FMU is "
                  "(%.17g)", t, m->time);
        return fmi3Error;
    }
    s.early_return_allowed = m->early_return_allowed;
    s.terminate = 0;
    s.t_reached = t + h;
    if (model_do_step(m, t, h, &s)) {
        m->mode = S_ERROR;
        return fmi3Error;
    }
    m->time = s.t_reached;
    m->stop_requested = s.terminate;
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = s.terminate ? fmi3True : fmi3False;
    if (earlyReturn) *earlyReturn = s.t_reached < t + h ? fmi3True : fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = s.t_reached;
    return fmi3OK;
}

/* ---- what these FMUs do not support: refused with a message ---------------------------- */

#define REFUSE(what)                                                            \
    do {                                                                        \
        fmu_error((Instance *)instance, "%s: not supported by this FMU (%s)",   \
                  __func__, what);                                              \
        return fmi3Error;                                                       \
    } while (0)

fmi3Status fmi3EnterStepMode(fmi3Instance instance) { REFUSE("no event mode"); }
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    REFUSE("no structural parameters");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    REFUSE("no structural parameters");
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { REFUSE("no event mode"); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    (void)discreteStatesNeedUpdate; (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged; (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined; (void)nextEventTime;
    REFUSE("no event mode");
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    (void)valueReferences; (void)nValueReferences; (void)values;
    REFUSE("no clocks");
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    (void)valueReferences; (void)nValueReferences; (void)values;
    REFUSE("no clocks");
}
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    REFUSE("dependencies are in the model description only");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    REFUSE("dependencies are in the model description only");
}
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    (void)FMUState;
    REFUSE("canGetAndSetFMUState=\"false\"");
}
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    (void)FMUState;
    REFUSE("canGetAndSetFMUState=\"false\"");
}
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    (void)FMUState;
    REFUSE("canGetAndSetFMUState=\"false\"");
}
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    (void)FMUState; (void)size;
    REFUSE("canSerializeFMUState=\"false\"");
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    (void)FMUState; (void)serializedState; (void)size;
    REFUSE("canSerializeFMUState=\"false\"");
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    (void)serializedState; (void)size; (void)FMUState;
    REFUSE("canSerializeFMUState=\"false\"");
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                        const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    REFUSE("providesDirectionalDerivatives=\"false\"");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    REFUSE("providesAdjointDerivatives=\"false\"");
}
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    (void)valueReferences; (void)nValueReferences; (void)orders; (void)values; (void)nValues;
    REFUSE("maxOutputDerivativeOrder=\"0\"");
}
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance,
                                  const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals; (void)qualifiers;
    REFUSE("no clocks");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance,
                                   const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    (void)qualifiers;
    REFUSE("no clocks");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    REFUSE("no clocks");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    REFUSE("no clocks");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance,
                                  const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals;
    REFUSE("no clocks");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance,
                                   const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    REFUSE("no clocks");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    REFUSE("no clocks");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    REFUSE("no clocks");
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    REFUSE("co-simulation only, no scheduled execution");
}

/* model exchange */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    REFUSE("co-simulation only");
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    REFUSE("co-simulation only");
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    (void)time;
    REFUSE("co-simulation only");
}
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    (void)continuousStates; (void)nContinuousStates;
    REFUSE("co-simulation only");
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    (void)derivatives; (void)nContinuousStates;
    REFUSE("co-simulation only");
}
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    (void)eventIndicators; (void)nEventIndicators;
    REFUSE("co-simulation only");
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    (void)continuousStates; (void)nContinuousStates;
    REFUSE("co-simulation only");
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    (void)nominals; (void)nContinuousStates;
    REFUSE("co-simulation only");
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    (void)nEventIndicators;
    REFUSE("co-simulation only");
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    (void)nContinuousStates;
    REFUSE("co-simulation only");
}
