/*
 * FMI 3.0 co-simulation: the fmi3 signatures over the glue's core (../glue/core.h), which
 * holds the logic once for FMI 2 and FMI 3; every model file builds unchanged with either.
 *
 * Types: Float64 <-> Values.r, Int32 <-> Values.i, Boolean <-> Values.i (0/1), String <->
 * Values.s; value references are the FMI 2 ones (0 .. N_VARIABLES-1), and the independent
 * variable time that FMI 3 requires is TIME_VR = N_VARIABLES (Float64, get only).
 * Co-simulation only: the Model Exchange and Scheduled Execution entry points, event mode,
 * clocks, binaries and the other numeric types report fmi3Error with a logged message.
 */
#include <string.h>

#include "core.h"
#include "fmi3Functions.h"

/* the core's unsigned value references and int Int32s are FMI 3's */
typedef char fmi3_vr_is_unsigned[sizeof(fmi3ValueReference) == sizeof(unsigned) ? 1 : -1];
typedef char fmi3_int32_is_int[sizeof(fmi3Int32) == sizeof(int) ? 1 : -1];

/* FMI 3 messages are plain text, not printf formats */
static void send(const GlueHost *host, const char *name, GlueStatus status,
                 const char *category, const char *text) {
    (void)name;
    ((fmi3LogMessageCallback)host->logger)(host->env, (fmi3Status)status, category, text);
}

static const char *const CATEGORIES[] = {"logStatusWarning", "logStatusDiscard",
                                         "logStatusError", "logStatusFatal", NULL};

static const GlueVersion FMI3 = {
    "fmi3", {"Float64", "Int32", "Boolean", "String"},
    {"instantiated", "initialization mode", "step mode", "terminated", "error"},
    CATEGORIES, "token", "FMI3GLU", 0x46334753u, 1, send};

#define VR(vr) ((const unsigned *)(vr))

/* Every variable is a scalar: nValues must equal nValueReferences (else logged, 0) */
static int scalars(fmi3Instance instance, const char *fn, size_t nvr, size_t nvalues) {
    if (nvalues == nvr) return 1;
    if (instance)
        LOG_ERROR((Instance *)instance, "%s: nValues = %lu, but %lu scalar variables", fn,
                  (unsigned long)nvalues, (unsigned long)nvr);
    return 0;
}

/* ---- common functions ---- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                               size_t nCategories, const fmi3String categories[]) {
    return (fmi3Status)glue_set_debug_logging(instance, "fmi3SetDebugLogging", loggingOn,
                                              nCategories, categories);
}

static GlueHost host_of(fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage) {
    GlueHost host = {NULL, NULL, NULL, NULL};      /* memory: the C library */
    host.logger = (void (*)(void))logMessage;
    host.env = env;
    return host;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    GlueHost host = host_of(instanceEnvironment, logMessage);
#if defined(ME_STATES)      /* a Model Exchange FMU (variables.h; entry points: me/me3.c) */
    const char *name = instanceName ? instanceName : "";
    (void)resourcePath; (void)visible;
    if (!instantiationToken || strcmp(instantiationToken, MODEL_GUID) != 0) {
        glue_log_early(&FMI3, &host, name, "%s: wrong instantiation token %s (this binary is "
                       "%s)", MODEL_IDENTIFIER_STRING,
                       instantiationToken ? instantiationToken : "(null)", MODEL_GUID);
        return NULL;
    }
    return glue_instantiate(&FMI3, &host, name, loggingOn);
#else
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    glue_log_early(&FMI3, &host, instanceName, "%s supports co-simulation only, not model "
                   "exchange", MODEL_IDENTIFIER_STRING);
    return NULL;
#endif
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
    GlueHost host = host_of(instanceEnvironment, logMessage);
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    glue_log_early(&FMI3, &host, instanceName, "%s supports co-simulation only, not "
                   "scheduled execution", MODEL_IDENTIFIER_STRING);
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
    GlueHost host = host_of(instanceEnvironment, logMessage);
    Instance *inst;
    (void)resourcePath;         /* the models need no resources */
    (void)visible;
    (void)earlyReturnAllowed;   /* steps never return early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;   /* providesIntermediateUpdate is false */
#if defined(ME_STATES)
    glue_log_early(&FMI3, &host, name, "%s is a Model Exchange FMU, not co-simulation",
                   MODEL_IDENTIFIER_STRING);
    return NULL;
#endif
    if (eventModeUsed) {
        glue_log_early(&FMI3, &host, name, "%s has no event mode (hasEventMode is false): "
                       "instantiate it with eventModeUsed = false", MODEL_IDENTIFIER_STRING);
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        glue_log_early(&FMI3, &host, name, "%s provides no intermediate variables",
                       MODEL_IDENTIFIER_STRING);
        return NULL;
    }
    if (!instantiationToken || strcmp(instantiationToken, MODEL_GUID) != 0) {
        glue_log_early(&FMI3, &host, name, "%s: wrong instantiation token %s (this binary is "
                       "%s)", MODEL_IDENTIFIER_STRING,
                       instantiationToken ? instantiationToken : "(null)", MODEL_GUID);
        return NULL;
    }
    inst = glue_instantiate(&FMI3, &host, name, loggingOn);
    if (inst) LOG_DEBUG(inst, "fmi3InstantiateCoSimulation: %s '%s', token %s",
                        MODEL_IDENTIFIER_STRING, inst->name, MODEL_GUID);
    return inst;
}

void fmi3FreeInstance(fmi3Instance instance) { glue_free((Instance *)instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    const char *fn = "fmi3EnterInitializationMode";
    Instance *inst = glue_enter(instance, fn, PHASE_INSTANTIATED);
    (void)toleranceDefined;     /* fixed-step models */
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!inst || glue_start_time(inst, fn, startTime) != GLUE_OK) return fmi3Error;
    return (fmi3Status)glue_enter_initialization(inst, fn);
}

GLUE_FORWARD(fmi3Status, fmi3ExitInitializationMode, fmi3Instance, glue_exit_initialization)
GLUE_FORWARD(fmi3Status, fmi3Terminate, fmi3Instance, glue_terminate)
GLUE_FORWARD(fmi3Status, fmi3Reset, fmi3Instance, glue_reset)

/* ---- getting and setting the supported types ---- */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    if (!scalars(instance, "fmi3GetFloat64", nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)glue_get_reals(instance, "fmi3GetFloat64", VR(valueReferences),
                                      nValueReferences, values);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues) {
    if (!scalars(instance, "fmi3GetInt32", nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)glue_get_ints(instance, "fmi3GetInt32", VR(valueReferences),
                                     nValueReferences, (int *)values, TYPE_INTEGER);
}

/* fmi3Boolean is C's bool: converted here, checked by the core */
fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Boolean values[], size_t nValues) {
    const char *fn = "fmi3GetBoolean";
    Instance *inst = glue_enter(instance, fn, ANY_PHASE);
    size_t k;
    if (!scalars(instance, fn, nValueReferences, nValues) || !inst ||
        !glue_check_refs(inst, fn, VR(valueReferences), nValueReferences, values,
                         TYPE_BOOLEAN, 0))
        return fmi3Error;
    for (k = 0; k < nValueReferences; k++) values[k] = inst->v.i[valueReferences[k]] != 0;
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, fmi3String values[], size_t nValues) {
    if (!scalars(instance, "fmi3GetString", nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)glue_get_strings(instance, "fmi3GetString", VR(valueReferences),
                                        nValueReferences, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    if (!scalars(instance, "fmi3SetFloat64", nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)glue_set_reals(instance, "fmi3SetFloat64", VR(valueReferences),
                                      nValueReferences, values);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues) {
    if (!scalars(instance, "fmi3SetInt32", nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)glue_set_ints(instance, "fmi3SetInt32", VR(valueReferences),
                                     nValueReferences, (const int *)values, TYPE_INTEGER);
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Boolean values[], size_t nValues) {
    const char *fn = "fmi3SetBoolean";
    Instance *inst = glue_enter(instance, fn, SETTABLE);
    size_t k;
    if (!scalars(instance, fn, nValueReferences, nValues) || !inst ||
        !glue_check_refs(inst, fn, VR(valueReferences), nValueReferences, values,
                         TYPE_BOOLEAN, 1))
        return fmi3Error;
    for (k = 0; k < nValueReferences; k++) inst->v.i[valueReferences[k]] = values[k] ? 1 : 0;
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const fmi3String values[], size_t nValues) {
    if (!scalars(instance, "fmi3SetString", nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)glue_set_strings(instance, "fmi3SetString", VR(valueReferences),
                                        nValueReferences, values);
}

/* Int64: FMI 3 gets and sets Enumerations with fmi3GetInt64/fmi3SetInt64; the models' are
 * Integers to the glue (variables.h declares them TYPE_INTEGER), held as ints */
fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int64 values[], size_t nValues) {
    const char *fn = "fmi3GetInt64";
    Instance *inst = glue_enter(instance, fn, ANY_PHASE);
    size_t k;
    if (!scalars(instance, fn, nValueReferences, nValues) || !inst ||
        !glue_check_refs(inst, fn, VR(valueReferences), nValueReferences, values,
                         TYPE_INTEGER, 0))
        return fmi3Error;
    for (k = 0; k < nValueReferences; k++) values[k] = inst->v.i[valueReferences[k]];
    return fmi3OK;
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int64 values[], size_t nValues) {
    const char *fn = "fmi3SetInt64";
    Instance *inst = glue_enter(instance, fn, SETTABLE);
    size_t k;
    if (!scalars(instance, fn, nValueReferences, nValues) || !inst ||
        !glue_check_refs(inst, fn, VR(valueReferences), nValueReferences, values,
                         TYPE_INTEGER, 1))
        return fmi3Error;
    for (k = 0; k < nValueReferences; k++)
        if (values[k] < -2147483647 - 1 || values[k] > 2147483647) {   /* a 32-bit int */
            LOG_ERROR(inst, "%s: the value for %s (%.17g) is beyond an int", fn,
                      VARIABLES[valueReferences[k]].name, (double)values[k]);
            return fmi3Error;
        }
    for (k = 0; k < nValueReferences; k++) inst->v.i[valueReferences[k]] = (int)values[k];
    return fmi3OK;
}

/* ---- types the models do not have: every value reference is of another type ---- */

static fmi3Status no_such_type(fmi3Instance instance, const char *fn, size_t nvr) {
    Instance *inst = (Instance *)instance;
    if (nvr == 0) return fmi3OK;
    if (inst) LOG_ERROR(inst, "%s: %s has no variables of this type", fn, MODEL_IDENTIFIER_STRING);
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

GLUE_FORWARD1(fmi3Status, fmi3GetFMUState, fmi3Instance, fmi3FMUState *, glue_get_state)
GLUE_FORWARD1(fmi3Status, fmi3SetFMUState, fmi3Instance, fmi3FMUState, glue_set_state)
GLUE_FORWARD1(fmi3Status, fmi3FreeFMUState, fmi3Instance, fmi3FMUState *, glue_free_state)

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    return (fmi3Status)glue_serialized_size(instance, "fmi3SerializedFMUStateSize", FMUState,
                                            size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    return (fmi3Status)glue_serialize(instance, "fmi3SerializeFMUState", FMUState,
                                      serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    return (fmi3Status)glue_deserialize(instance, "fmi3DeserializeFMUState", serializedState,
                                        size, FMUState);
}

/* ---- stepping ---- */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *inst = (Instance *)instance;
    GlueStatus status;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (eventHandlingNeeded) *eventHandlingNeeded = false;
    if (terminateSimulation) *terminateSimulation = false;
    if (earlyReturn) *earlyReturn = false;
    status = glue_do_step(instance, "fmi3DoStep", currentCommunicationPoint,
                          communicationStepSize);
    if (inst && lastSuccessfulTime) *lastSuccessfulTime = inst->time;
    return (fmi3Status)status;
}

/* ---- not supported: logged fmi3Error ---- */

static fmi3Status refuse(fmi3Instance instance, const char *fn, const char *why) {
    return (fmi3Status)glue_unsupported(instance, fn, why);
}

#define NO_ME "the FMU is co-simulation only (no ModelExchange element)"
#define NO_SE "the FMU is co-simulation only (no ScheduledExecution element)"
#define NO_EVENTS "hasEventMode is false"
#define NO_CLOCKS "the FMU has no clocks"

#if !defined(ME_STATES)     /* a Model Exchange FMU has these in me/me3.c */
fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    return refuse(instance, "fmi3EnterEventMode", NO_EVENTS);
}
#endif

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

#if !defined(ME_STATES)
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
#endif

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
#if !defined(ME_STATES)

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
#endif

/* Scheduled Execution */

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    return refuse(instance, "fmi3ActivateModelPartition", NO_SE);
}
