/* Model Exchange written once for FMI 2 and 3 (me_core.c); the version files me2.c and
 * me3.c turn their arguments into these calls. Each returns the version's status number. */
#ifndef ME_CORE_H
#define ME_CORE_H

#include "core.h"
#include "model_me.h"

/* continuous = 0: enter event mode (from either mode); 1: continuous-time (from event) */
GlueStatus me_enter_mode(void *c, const char *fn, int continuous);
/* the discrete part at an event (event mode) */
GlueStatus me_update(void *c, const char *fn, int *states_changed, int *next_defined,
                     double *next_time);
GlueStatus me_completed_step(void *c, const char *fn);
GlueStatus me_set_time(void *c, const char *fn, double time);
GlueStatus me_set_states(void *c, const char *fn, const double x[], size_t nx);
GlueStatus me_get_derivatives(void *c, const char *fn, double dx[], size_t nx);
GlueStatus me_get_indicators(void *c, const char *fn, double z[], size_t nz);
GlueStatus me_get_states(void *c, const char *fn, double x[], size_t nx);
GlueStatus me_get_nominals(void *c, const char *fn, double x[], size_t nx);

/* FMI ME: outputs are functions of the time, states and inputs. The core marks them stale
 * when an input is set after initialisation (as SetTime and SetContinuousStates do here),
 * and refreshes them before a get returns values. */
#define me_outputs_stale MGL_NAME(me_outputs_stale)
#define me_refresh_outputs MGL_NAME(me_refresh_outputs)
void me_outputs_stale(Instance *inst);
void me_refresh_outputs(Instance *inst);

#endif
