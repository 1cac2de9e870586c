/*
 * FMI 2.0 Model Exchange: the ME functions over the glue's core (../glue/core.h: the
 * instance, its phase, logging) and a model's ME contract (model_me.h). The common
 * functions (instantiation, get/set, initialisation, FMU states) are fmi2/fmi2_glue.c's,
 * compiled with this file. After initialisation the core's phase is PHASE_STEP; the FMI 2
 * mode within it (event or continuous-time) is the MeHeader at the start of the state block.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core.h"
#include "fmi2Functions.h"
#include "model_me.h"

#if defined(FMI2_FUNCTION_PREFIX)
#undef fmi2FullName
#define fmi2FullName(name) MGL_NAME(name)
#endif

static MeHeader *header(Instance *inst) { return (MeHeader *)inst->state; }

/* The instance if c is one, initialised, in one of the modes (a mask of 1 << MeMode) */
static Instance *enter_me(fmi2Component c, const char *fn, unsigned modes) {
    Instance *inst = glue_enter(c, fn, PHASE_STEP);
    if (!inst) return NULL;
    if (!((1u << header(inst)->mode) & modes)) {
        LOG_ERROR(inst, "%s is not allowed in %s mode", fn,
                  header(inst)->mode == ME_EVENT_MODE ? "event" : "continuous-time");
        return NULL;
    }
    return inst;
}

#define EVENT (1u << ME_EVENT_MODE)
#define CONTINUOUS (1u << ME_CONTINUOUS_MODE)

static int check_size(Instance *inst, const char *fn, const void *p, size_t n, size_t want,
                      const char *what) {
    if (n != want || (n && !p)) {
        LOG_ERROR(inst, "%s: %lu %s given, %s has %lu", fn, (unsigned long)n, what,
                  MODEL_IDENTIFIER_STRING, (unsigned long)want);
        return 0;
    }
    return 1;
}

/* a model's failure: logged, and the instance goes to the error phase (as the core does) */
static fmi2Status failed(Instance *inst, const char *fn, const char *msg) {
    LOG_ERROR(inst, "%s: %s", fn, msg);
    inst->phase = PHASE_ERROR;
    return fmi2Error;
}

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    Instance *inst = enter_me(c, "fmi2EnterEventMode", EVENT | CONTINUOUS);
    if (!inst) return fmi2Error;
    header(inst)->mode = ME_EVENT_MODE;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Instance *inst = enter_me(c, "fmi2NewDiscreteStates", EVENT);
    char msg[MESSAGE_MAX] = "";
    int changed = 0, defined = 0;
    double next = 0.0;
    if (!inst) return fmi2Error;
    if (!info) {
        LOG_ERROR(inst, "fmi2NewDiscreteStates: eventInfo is NULL");
        return fmi2Error;
    }
    if (model_me_event(&inst->v, inst->state, &changed, &defined, &next, msg))
        return failed(inst, "fmi2NewDiscreteStates", msg);
    info->newDiscreteStatesNeeded = fmi2False;     /* one pass settles the event */
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = defined ? fmi2True : fmi2False;
    info->nextEventTime = next;
    LOG_DEBUG(inst, "fmi2NewDiscreteStates at t = %.17g: states %s%s", inst->time,
              changed ? "changed" : "unchanged", defined ? ", next time event" : "");
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    Instance *inst = enter_me(c, "fmi2EnterContinuousTimeMode", EVENT);
    if (!inst) return fmi2Error;
    header(inst)->mode = ME_CONTINUOUS_MODE;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    Instance *inst = enter_me(c, "fmi2CompletedIntegratorStep", CONTINUOUS);
    char msg[MESSAGE_MAX] = "";
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!inst) return fmi2Error;
    if (!enterEventMode || !terminateSimulation) {
        LOG_ERROR(inst, "fmi2CompletedIntegratorStep: a result pointer is NULL");
        return fmi2Error;
    }
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    if (model_me_step_done(&inst->v, inst->state, msg))
        return failed(inst, "fmi2CompletedIntegratorStep", msg);
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    Instance *inst = enter_me(c, "fmi2SetTime", EVENT | CONTINUOUS);
    char msg[MESSAGE_MAX] = "";
    if (!inst) return fmi2Error;
    if (!isfinite(time)) {
        LOG_ERROR(inst, "fmi2SetTime: time %g is not a finite number", time);
        return fmi2Error;
    }
    inst->time = time;
    if (model_me_set_time(&inst->v, inst->state, time, msg))
        return failed(inst, "fmi2SetTime", msg);
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Instance *inst = enter_me(c, "fmi2SetContinuousStates", EVENT | CONTINUOUS);
    char msg[MESSAGE_MAX] = "";
    if (!inst) return fmi2Error;
    if (!check_size(inst, "fmi2SetContinuousStates", x, nx, ME_STATES, "states")) return fmi2Error;
    if (model_me_set_states(&inst->v, inst->state, x, msg))
        return failed(inst, "fmi2SetContinuousStates", msg);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Instance *inst = enter_me(c, "fmi2GetDerivatives", EVENT | CONTINUOUS);
    char msg[MESSAGE_MAX] = "";
    if (!inst) return fmi2Error;
    if (!check_size(inst, "fmi2GetDerivatives", dx, nx, ME_STATES, "derivatives"))
        return fmi2Error;
    if (model_me_derivatives(&inst->v, inst->state, dx, msg))
        return failed(inst, "fmi2GetDerivatives", msg);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    Instance *inst = enter_me(c, "fmi2GetEventIndicators", EVENT | CONTINUOUS);
    char msg[MESSAGE_MAX] = "";
    if (!inst) return fmi2Error;
    if (!check_size(inst, "fmi2GetEventIndicators", z, nz, ME_INDICATORS, "event indicators"))
        return fmi2Error;
    if (model_me_indicators(&inst->v, inst->state, z, msg))
        return failed(inst, "fmi2GetEventIndicators", msg);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Instance *inst = enter_me(c, "fmi2GetContinuousStates", EVENT | CONTINUOUS);
    if (!inst) return fmi2Error;
    if (!check_size(inst, "fmi2GetContinuousStates", x, nx, ME_STATES, "states")) return fmi2Error;
    model_me_get_states(inst->state, x);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    Instance *inst = enter_me(c, "fmi2GetNominalsOfContinuousStates", EVENT | CONTINUOUS);
    if (!inst) return fmi2Error;
    if (!check_size(inst, "fmi2GetNominalsOfContinuousStates", x_nominal, nx, ME_STATES,
                    "nominals"))
        return fmi2Error;
    model_me_nominals(x_nominal);
    return fmi2OK;
}
