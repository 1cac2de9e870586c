/*
 * Model Exchange, written once for FMI 2 and FMI 3 (me2.c, me3.c have only the signatures):
 * the ME functions over the glue's core (../glue/core.h: the instance, its phase, logging)
 * and a model's ME contract (model_me.h). After initialisation the core's phase is
 * PHASE_STEP; the mode within it (event or continuous-time) is the MeHeader at the start of
 * the model's state block, so that FMU states carry it.
 */
#include "me_core.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static MeHeader *header(Instance *inst) { return (MeHeader *)inst->state; }

/* The instance if c is one, initialised, in one of the modes (a mask of 1 << MeMode) */
static Instance *enter_me(void *c, const char *fn, unsigned modes) {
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
#define ANY_MODE (EVENT | CONTINUOUS)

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
static GlueStatus failed(Instance *inst, const char *fn, const char *msg) {
    LOG_ERROR(inst, "%s: %s", fn, msg);
    inst->phase = PHASE_ERROR;
    return GLUE_ERROR;
}

GlueStatus me_enter_mode(void *c, const char *fn, int continuous) {
    Instance *inst = enter_me(c, fn, continuous ? EVENT : ANY_MODE);
    if (!inst) return GLUE_ERROR;
    header(inst)->mode = continuous ? ME_CONTINUOUS_MODE : ME_EVENT_MODE;
    return GLUE_OK;
}

GlueStatus me_update(void *c, const char *fn, int *states_changed, int *next_defined,
                     double *next_time) {
    Instance *inst = enter_me(c, fn, EVENT);
    char msg[MESSAGE_MAX] = "";
    if (!inst) return GLUE_ERROR;
    *states_changed = *next_defined = 0;
    *next_time = 0.0;
    if (model_me_event(&inst->v, inst->state, states_changed, next_defined, next_time, msg))
        return failed(inst, fn, msg);
    LOG_DEBUG(inst, "%s at t = %.17g: states %s%s", fn, inst->time,
              *states_changed ? "changed" : "unchanged", *next_defined ? ", next time event" : "");
    return GLUE_OK;
}

GlueStatus me_completed_step(void *c, const char *fn) {
    Instance *inst = enter_me(c, fn, CONTINUOUS);
    char msg[MESSAGE_MAX] = "";
    if (!inst) return GLUE_ERROR;
    if (model_me_step_done(&inst->v, inst->state, msg)) return failed(inst, fn, msg);
    return GLUE_OK;
}

void me_outputs_stale(Instance *inst) { header(inst)->stale = 1; }

void me_refresh_outputs(Instance *inst) {
    if (inst->phase != PHASE_STEP || !header(inst)->stale) return;
    model_me_outputs(&inst->v, inst->state);
    header(inst)->stale = 0;
}

GlueStatus me_set_time(void *c, const char *fn, double time) {
    Instance *inst = enter_me(c, fn, ANY_MODE);
    if (!inst) return GLUE_ERROR;
    if (!isfinite(time)) {
        LOG_ERROR(inst, "%s: time %g is not a finite number", fn, time);
        return GLUE_ERROR;
    }
    inst->time = time;
    model_me_set_time(inst->state, time);
    me_outputs_stale(inst);
    return GLUE_OK;
}

GlueStatus me_set_states(void *c, const char *fn, const double x[], size_t nx) {
    Instance *inst = enter_me(c, fn, ANY_MODE);
    if (!inst) return GLUE_ERROR;
    if (!check_size(inst, fn, x, nx, ME_STATES, "states")) return GLUE_ERROR;
    model_me_set_states(inst->state, x);
    me_outputs_stale(inst);
    return GLUE_OK;
}

GlueStatus me_get_derivatives(void *c, const char *fn, double dx[], size_t nx) {
    Instance *inst = enter_me(c, fn, ANY_MODE);
    char msg[MESSAGE_MAX] = "";
    if (!inst) return GLUE_ERROR;
    if (!check_size(inst, fn, dx, nx, ME_STATES, "derivatives")) return GLUE_ERROR;
    if (model_me_derivatives(&inst->v, inst->state, dx, msg)) return failed(inst, fn, msg);
    return GLUE_OK;
}

GlueStatus me_get_indicators(void *c, const char *fn, double z[], size_t nz) {
    Instance *inst = enter_me(c, fn, ANY_MODE);
    char msg[MESSAGE_MAX] = "";
    if (!inst) return GLUE_ERROR;
    if (!check_size(inst, fn, z, nz, ME_INDICATORS, "event indicators")) return GLUE_ERROR;
    if (model_me_indicators(&inst->v, inst->state, z, msg)) return failed(inst, fn, msg);
    return GLUE_OK;
}

GlueStatus me_get_states(void *c, const char *fn, double x[], size_t nx) {
    Instance *inst = enter_me(c, fn, ANY_MODE);
    if (!inst) return GLUE_ERROR;
    if (!check_size(inst, fn, x, nx, ME_STATES, "states")) return GLUE_ERROR;
    model_me_get_states(inst->state, x);
    return GLUE_OK;
}

GlueStatus me_get_nominals(void *c, const char *fn, double x[], size_t nx) {
    Instance *inst = enter_me(c, fn, ANY_MODE);
    if (!inst) return GLUE_ERROR;
    if (!check_size(inst, fn, x, nx, ME_STATES, "nominals")) return GLUE_ERROR;
    model_me_nominals(x);
    return GLUE_OK;
}
