/*
 * FMI 2.0 Model Exchange: the fmi2 ME signatures over me_core.c (written once for FMI 2 and
 * FMI 3). The common functions (instantiation, get/set, initialisation, FMU states) are
 * fmi2/fmi2_glue.c's, compiled with this file.
 */
#include "fmi2Functions.h"
#include "me_core.h"

#if defined(FMI2_FUNCTION_PREFIX)
#undef fmi2FullName
#define fmi2FullName(name) MGL_NAME(name)
#endif

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    return (fmi2Status)me_enter_mode(c, "fmi2EnterEventMode", 0);
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    int changed, defined;
    double next;
    GlueStatus s;
    if (!info) return fmi2Error;                   /* a host's bug: nothing to tell it by */
    s = me_update(c, "fmi2NewDiscreteStates", &changed, &defined, &next);
    if (s != GLUE_OK) return (fmi2Status)s;
    info->newDiscreteStatesNeeded = fmi2False;     /* one pass settles the event */
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = defined ? fmi2True : fmi2False;
    info->nextEventTime = next;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    return (fmi2Status)me_enter_mode(c, "fmi2EnterContinuousTimeMode", 1);
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!enterEventMode || !terminateSimulation) return fmi2Error;   /* as above */
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return (fmi2Status)me_completed_step(c, "fmi2CompletedIntegratorStep");
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    return (fmi2Status)me_set_time(c, "fmi2SetTime", time);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    return (fmi2Status)me_set_states(c, "fmi2SetContinuousStates", x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    return (fmi2Status)me_get_derivatives(c, "fmi2GetDerivatives", dx, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    return (fmi2Status)me_get_indicators(c, "fmi2GetEventIndicators", z, nz);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    return (fmi2Status)me_get_states(c, "fmi2GetContinuousStates", x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    return (fmi2Status)me_get_nominals(c, "fmi2GetNominalsOfContinuousStates", x_nominal, nx);
}
