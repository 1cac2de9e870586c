/* me_host_fmi.h -- what differs between FMI 2.0 and FMI 3.0 for me_host.c, the ME host built
 * for either version from one source: cc -DME_HOST_FMI=3 (FMI 3.0) or without it (FMI 2.0).
 *
 * The Model Exchange calls the host makes are the same in both versions up to their names
 * and a few arguments: FMI_V(fmi2 form, fmi3 form) picks one, ME_CALLS lists every call once
 * (the host's name for it, the FMI name without its prefix), AND_N_VALUES(n) is FMI 3's
 * element count of the getters and setters and AND_EXPERIMENT fmi3EnterInitializationMode's
 * experiment (FMI 2 sets it up by fmi2SetupExperiment). What has another shape (the
 * instantiation, the event iteration, the logger) is in me_host.c, one small function each
 * per version.
 */
#ifndef ME_HOST_FMI_H
#define ME_HOST_FMI_H

#ifndef ME_HOST_FMI
#define ME_HOST_FMI 2
#endif

#if ME_HOST_FMI == 3
#include "fmi3FunctionTypes.h"
#define FMI_V(fmi2_form, fmi3_form) fmi3_form
#define FMI_PREFIX fmi3
#define AND_N_VALUES(n) , (n)
#define AND_EXPERIMENT(start, stop) , fmi3False, 0.0, (start), fmi3True, (stop)
#define ME_CALLS_OF_ONE_VERSION(X) X(set_enumeration, SetInt64)
#elif ME_HOST_FMI == 2
#include "fmi2FunctionTypes.h"
#define FMI_V(fmi2_form, fmi3_form) fmi2_form
#define FMI_PREFIX fmi2
#define AND_N_VALUES(n)
#define AND_EXPERIMENT(start, stop)          /* fmi2SetupExperiment's, in start() */
#define ME_CALLS_OF_ONE_VERSION(X) X(setup_experiment, SetupExperiment)
#define set_enumeration set_integer         /* an Enumeration is an Integer */
#else
#error "ME_HOST_FMI is 2 or 3"
#endif

typedef FMI_V(fmi2Component, fmi3Instance) Instance;
typedef FMI_V(fmi2Boolean, fmi3Boolean) Boolean;
typedef FMI_V(fmi2Real, fmi3Float64) Real;
typedef FMI_V(fmi2Integer, fmi3Int32) Integer;
typedef FMI_V(fmi2Integer, fmi3Int64) Enumeration;   /* FMI 2 sets them as Integers */
typedef FMI_V(fmi2ValueReference, fmi3ValueReference) ValueReference;
#define FMI_OK FMI_V(fmi2OK, fmi3OK)
#define FMI_TRUE FMI_V(fmi2True, fmi3True)
#define FMI_FALSE FMI_V(fmi2False, fmi3False)

#define ME_CALLS(X)                                                          \
    X(enter_initialization, EnterInitializationMode)                         \
    X(exit_initialization, ExitInitializationMode)                           \
    X(set_real, FMI_V(SetReal, SetFloat64))                                  \
    X(set_integer, FMI_V(SetInteger, SetInt32))                              \
    X(get_real, FMI_V(GetReal, GetFloat64))                                  \
    X(update_discrete_states, FMI_V(NewDiscreteStates, UpdateDiscreteStates)) \
    X(enter_event_mode, EnterEventMode)                                      \
    X(enter_continuous_time_mode, EnterContinuousTimeMode)                   \
    X(set_time, SetTime)                                                     \
    X(set_states, SetContinuousStates)                                       \
    X(get_states, GetContinuousStates)                                       \
    X(get_derivatives, FMI_V(GetDerivatives, GetContinuousStateDerivatives)) \
    X(get_indicators, GetEventIndicators)                                    \
    X(completed_integrator_step, CompletedIntegratorStep)                    \
    X(terminate, Terminate)                                                  \
    X(free_instance, FreeInstance)                                           \
    X(instantiate, FMI_V(Instantiate, InstantiateModelExchange))             \
    ME_CALLS_OF_ONE_VERSION(X)

/* the name pasted after the prefix only once FMI_V and FMI_PREFIX are expanded */
#define ME_PASTE(a, b, c) a##b##c
#define ME_JOIN(a, b, c) ME_PASTE(a, b, c)
#define ME_TEXT_(x) #x
#define ME_TEXT(x) ME_TEXT_(x)
#define ME_TYPE(name) ME_JOIN(FMI_PREFIX, name, TYPE)       /* fmi2SetTimeTYPE */
#define ME_SYMBOL(name) ME_TEXT(ME_JOIN(FMI_PREFIX, name, )) /* "fmi2SetTime" */

#endif
