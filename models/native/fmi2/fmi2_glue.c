/*
 * FMI 2.0 co-simulation: the fmi2 signatures over the glue's core (../glue/core.h), which
 * holds the logic once for FMI 2 and FMI 3. What is FMI 2's own: the logger (a printf
 * format: every '%' of a message is doubled), the host's memory functions, instantiation's
 * arguments, the status functions.
 */
#include <string.h>

#include "core.h"
#include "fmi2Functions.h"

#if defined(FMI2_FUNCTION_PREFIX)
/* a copy of fmi2Functions.h that drops the standard's prefix (fmpy's): put it back */
#undef fmi2FullName
#define fmi2FullName(name) MGL_NAME(name)
#endif

/* the core's unsigned value references and int Integers are FMI 2's */
typedef char fmi2_vr_is_unsigned[sizeof(fmi2ValueReference) == sizeof(unsigned) ? 1 : -1];

static void send(const GlueHost *host, const char *name, GlueStatus status,
                 const char *category, const char *text) {
    char escaped[2 * (MESSAGE_MAX + 512)];
    size_t i, k = 0;
    /* double every '%' so a model's message is shown as written, by formatting loggers and
     * plain ones alike */
    for (i = 0; text[i] && k + 2 < sizeof escaped; i++) {
        if (text[i] == '%') escaped[k++] = '%';
        escaped[k++] = text[i];
    }
    escaped[k] = '\0';
    ((fmi2CallbackLogger)host->logger)(host->env, name, (fmi2Status)status, category, escaped);
}

static const char *const CATEGORIES[] = {"logStatusWarning", "logStatusError", NULL};

static const GlueVersion FMI2 = {
    "fmi2", {"Real", "Integer", "Boolean", "String"},
    {"instantiated", "initialization mode", "step complete", "terminated", "error"},
    CATEGORIES, "GUID", "FMI2GLU", 0x46324753u, 0, send};

#define VR(vr) ((const unsigned *)(vr))

/* ---- common functions ---- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    return (fmi2Status)glue_set_debug_logging(c, "fmi2SetDebugLogging", loggingOn,
                                              nCategories, categories);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    const char *name = instanceName ? instanceName : "";
    GlueHost host = {NULL, NULL, NULL, NULL};
    Instance *inst;
    (void)fmuResourceLocation;      /* the models need no resources */
    (void)visible;
    if (functions) {
        host.logger = (void (*)(void))functions->logger;
        host.env = functions->componentEnvironment;
        host.allocate = functions->allocateMemory;
        host.release = functions->freeMemory;
    }
#if defined(ME_STATES)      /* a Model Exchange FMU (variables.h; entry points: me/me2.c) */
    if (fmuType != fmi2ModelExchange) {
        glue_log_early(&FMI2, &host, name, "%s is a Model Exchange FMU, not co-simulation",
                       MODEL_IDENTIFIER_STRING);
        return NULL;
    }
#else
    if (fmuType != fmi2CoSimulation) {
        glue_log_early(&FMI2, &host, name, "%s supports co-simulation only, not model "
                       "exchange", MODEL_IDENTIFIER_STRING);
        return NULL;
    }
#endif
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        glue_log_early(&FMI2, &host, name, "%s: wrong GUID %s (this binary is %s)",
                       MODEL_IDENTIFIER_STRING, fmuGUID ? fmuGUID : "(null)", MODEL_GUID);
        return NULL;
    }
    inst = glue_instantiate(&FMI2, &host, name, loggingOn != fmi2False);
    if (inst) LOG_DEBUG(inst, "fmi2Instantiate: %s, GUID %s", MODEL_IDENTIFIER_STRING,
                        MODEL_GUID);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) { glue_free((Instance *)c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = glue_enter(c, "fmi2SetupExperiment", PHASE_INSTANTIATED);
    (void)toleranceDefined;     /* fixed-step models */
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!inst) return fmi2Error;
    return (fmi2Status)glue_start_time(inst, "fmi2SetupExperiment", startTime);
}

GLUE_FORWARD(fmi2Status, fmi2EnterInitializationMode, fmi2Component, glue_enter_initialization)
GLUE_FORWARD(fmi2Status, fmi2ExitInitializationMode, fmi2Component, glue_exit_initialization)
GLUE_FORWARD(fmi2Status, fmi2Terminate, fmi2Component, glue_terminate)
GLUE_FORWARD(fmi2Status, fmi2Reset, fmi2Component, glue_reset)

/* ---- getting and setting values ---- */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    return (fmi2Status)glue_get_reals(c, "fmi2GetReal", VR(vr), nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    return (fmi2Status)glue_get_ints(c, "fmi2GetInteger", VR(vr), nvr, value, TYPE_INTEGER);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    return (fmi2Status)glue_get_ints(c, "fmi2GetBoolean", VR(vr), nvr, value, TYPE_BOOLEAN);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    return (fmi2Status)glue_get_strings(c, "fmi2GetString", VR(vr), nvr, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    return (fmi2Status)glue_set_reals(c, "fmi2SetReal", VR(vr), nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    return (fmi2Status)glue_set_ints(c, "fmi2SetInteger", VR(vr), nvr, value, TYPE_INTEGER);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    return (fmi2Status)glue_set_ints(c, "fmi2SetBoolean", VR(vr), nvr, value, TYPE_BOOLEAN);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    return (fmi2Status)glue_set_strings(c, "fmi2SetString", VR(vr), nvr, value);
}

/* ---- FMU states ---- */

GLUE_FORWARD1(fmi2Status, fmi2GetFMUstate, fmi2Component, fmi2FMUstate *, glue_get_state)
GLUE_FORWARD1(fmi2Status, fmi2SetFMUstate, fmi2Component, fmi2FMUstate, glue_set_state)
GLUE_FORWARD1(fmi2Status, fmi2FreeFMUstate, fmi2Component, fmi2FMUstate *, glue_free_state)

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    return (fmi2Status)glue_serialized_size(c, "fmi2SerializedFMUstateSize", FMUstate, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    return (fmi2Status)glue_serialize(c, "fmi2SerializeFMUstate", FMUstate,
                                      (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    return (fmi2Status)glue_deserialize(c, "fmi2DeSerializeFMUstate",
                                        (const unsigned char *)serializedState, size, FMUstate);
}

/* ---- not supported ---- */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown;
    (void)dvUnknown;
    return (fmi2Status)glue_unsupported(c, "fmi2GetDirectionalDerivative",
                                        "providesDirectionalDerivative is false");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return (fmi2Status)glue_unsupported(c, "fmi2SetRealInputDerivatives",
                                        "canInterpolateInputs is false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return (fmi2Status)glue_unsupported(c, "fmi2GetRealOutputDerivatives",
                                        "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return (fmi2Status)glue_unsupported(c, "fmi2CancelStep",
                                        "fmi2DoStep never runs asynchronously");
}

/* ---- stepping ---- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;     /* states are kept by the host, not by us */
    return (fmi2Status)glue_do_step(c, "fmi2DoStep", currentCommunicationPoint,
                                    communicationStepSize);
}

/* ---- status: steps are synchronous and never end the simulation early ---- */

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    Instance *inst = glue_enter(c, "fmi2GetStatus", ANY_PHASE);
    (void)s;
    (void)value;
    if (!inst) return fmi2Error;
    LOG_DEBUG(inst, "fmi2GetStatus: no asynchronous step, nothing to report");
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *inst = glue_enter(c, "fmi2GetRealStatus", ANY_PHASE);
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
    Instance *inst = glue_enter(c, "fmi2GetIntegerStatus", ANY_PHASE);
    (void)s;
    (void)value;
    return inst ? fmi2Discard : fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *inst = glue_enter(c, "fmi2GetBooleanStatus", ANY_PHASE);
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
    Instance *inst = glue_enter(c, "fmi2GetStringStatus", ANY_PHASE);
    (void)s;
    (void)value;
    return inst ? fmi2Discard : fmi2Error;
}
