/*
 * FMI 3.0 Model Exchange: the fmi3 ME signatures over me_core.c (written once for FMI 2 and
 * FMI 3). Instantiation and the common functions are fmi3/fmi3_glue.c's, compiled with this
 * file (which then leaves these functions to it).
 */
#include "fmi3Functions.h"
#include "me_core.h"

#if defined(FMI3_FUNCTION_PREFIX)
#undef fmi3FullName
#define fmi3FullName(name) MGL_NAME(name)
#endif

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    return (fmi3Status)me_enter_mode(instance, "fmi3EnterEventMode", 0);
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    int changed, defined;
    double next;
    GlueStatus s;
    if (!discreteStatesNeedUpdate || !terminateSimulation || !nominalsOfContinuousStatesChanged
        || !valuesOfContinuousStatesChanged || !nextEventTimeDefined || !nextEventTime)
        return fmi3Error;                          /* a host's bug: nothing to tell it by */
    s = me_update(instance, "fmi3UpdateDiscreteStates", &changed, &defined, &next);
    if (s != GLUE_OK) return (fmi3Status)s;
    *discreteStatesNeedUpdate = fmi3False;         /* one pass settles the event */
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = changed ? fmi3True : fmi3False;
    *nextEventTimeDefined = defined ? fmi3True : fmi3False;
    *nextEventTime = next;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    return (fmi3Status)me_enter_mode(instance, "fmi3EnterContinuousTimeMode", 1);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!enterEventMode || !terminateSimulation) return fmi3Error;   /* as above */
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return (fmi3Status)me_completed_step(instance, "fmi3CompletedIntegratorStep");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    return (fmi3Status)me_set_time(instance, "fmi3SetTime", time);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    return (fmi3Status)me_set_states(instance, "fmi3SetContinuousStates", continuousStates,
                                     nContinuousStates);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    return (fmi3Status)me_get_derivatives(instance, "fmi3GetContinuousStateDerivatives",
                                          derivatives, nContinuousStates);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    return (fmi3Status)me_get_indicators(instance, "fmi3GetEventIndicators", eventIndicators,
                                         nEventIndicators);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    return (fmi3Status)me_get_states(instance, "fmi3GetContinuousStates", continuousStates,
                                     nContinuousStates);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    return (fmi3Status)me_get_nominals(instance, "fmi3GetNominalsOfContinuousStates", nominals,
                                       nContinuousStates);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    (void)instance;
    if (!nEventIndicators) return fmi3Error;
    *nEventIndicators = ME_INDICATORS;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    (void)instance;
    if (!nContinuousStates) return fmi3Error;
    *nContinuousStates = ME_STATES;
    return fmi3OK;
}
