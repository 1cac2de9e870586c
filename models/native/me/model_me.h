/*
 * The contract between the Model Exchange entry points (me2.c, written once) and a model
 * file that offers Model Exchange (MaglevPlanarMotorME.c), beside glue/model.h's: the glue's
 * core instantiates, logs, checks value references, gets and sets values and initialises
 * (model_initialize); these functions give the continuous part and the events.
 *
 * The model's state block starts with an MeHeader (the FMI 2 mode the core does not know:
 * event or continuous-time), so that FMU states copy it with the rest. variables.h defines
 * ME_STATES and ME_INDICATORS (the counts the modelDescription declares).
 */
#ifndef MODEL_ME_H
#define MODEL_ME_H

#include "model.h"

typedef enum { ME_EVENT_MODE = 0, ME_CONTINUOUS_MODE = 1 } MeMode;

typedef struct {
    MeMode mode;
    int stale;          /* the outputs in Values predate the last SetTime / states / inputs */
} MeHeader;

/* Each returns 0, or non-zero with a message in msg[MESSAGE_MAX] that names the model (the
 * instance then goes to the error phase). The values in v are those the host has set; the
 * model writes its outputs there for the time, states and inputs it was given when
 * model_me_outputs is called (at the next get after a change: me_core.c). */
void model_me_set_time(void *state, double t);
void model_me_get_states(void *state, double x[ME_STATES]);
void model_me_set_states(void *state, const double x[ME_STATES]);
void model_me_outputs(Values *v, void *state);
void model_me_nominals(double x[ME_STATES]);
int model_me_derivatives(Values *v, void *state, double dx[ME_STATES], char *msg);
int model_me_indicators(Values *v, void *state, double z[ME_INDICATORS], char *msg);
/* the discrete part at an event: *states_changed, and the next time event if *next_defined */
int model_me_event(Values *v, void *state, int *states_changed, int *next_defined,
                   double *next_time, char *msg);
/* after an accepted integrator step (where the CS plant checks its domain) */
int model_me_step_done(Values *v, void *state, char *msg);

#endif
