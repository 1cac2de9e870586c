/* Plant FMU, Model Exchange (native flavour): FMI variables <-> src/plant_me.c (no physics
 * here). The plant is built as the co-simulation plant's model file builds it: that file is
 * compiled in here (as MaglevPlanarMotor_cs.inc in the FMU's sources), its two functions
 * renamed, so that the parameters, their checks and the initial outputs are the same code.
 * The variables are the co-simulation plant's plus the ME ones (models/build_native_me.py). */
#include <string.h>

#include "model_me.h"
#include "plant_me.h"

#pragma push_macro("model_initialize")
#pragma push_macro("model_do_step")
#pragma push_macro("MODEL_STATE_SIZE")
#undef model_initialize
#undef model_do_step
#undef MODEL_STATE_SIZE
#define model_initialize plant_cs_initialize
#define model_do_step plant_cs_do_step
#define MODEL_STATE_SIZE PLANT_CS_STATE_SIZE
#include "MaglevPlanarMotor_cs.inc"
#undef model_initialize
#undef model_do_step
#undef MODEL_STATE_SIZE
#pragma pop_macro("model_initialize")
#pragma pop_macro("model_do_step")
#pragma pop_macro("MODEL_STATE_SIZE")

typedef struct {
    MeHeader h;                /* first: me2.c reads it */
    State cs;                  /* the CS model file's: the plant, its readings' offsets */
    PlantME me;
} MeState;
const size_t MODEL_STATE_SIZE = sizeof(MeState);

typedef char me_sizes_agree[ME_STATES == N_STATES && ME_INDICATORS == ME_N_INDICATORS
                            ? 1 : -1];

/* "MaglevPlanarMotorME: at t = <t> s: <why>" */
static int me_failed(char *msg, double t, const char *why) {
    if (snprintf(msg, MESSAGE_MAX, "MaglevPlanarMotorME: at t = %.9g s: %s", t, why)
        >= MESSAGE_MAX)
        msg[MESSAGE_MAX - 1] = '\0';
    return 1;
}

/* the outputs (and the ME locals) at (time, x) with the inputs in v; the u and i readings
 * with the CS plant's offsets */
static void publish_me(Values *v, MeState *s) {
    PlantME *me = &s->me;
    Plant *pl = &s->cs.plant;
    double dx[N_STATES];
    memcpy(me->i_cmd, &v->r[GROUP_i_cmd], sizeof me->i_cmd);
    plant_me_outputs(me, pl, &v->r[GROUP_pose], &v->r[GROUP_rates], &v->r[GROUP_u],
                     &v->r[GROUP_i], &v->r[GROUP_wrench]);
    reading_offsets_apply(&s->cs.offsets, N_COILS, &v->r[GROUP_u], &v->r[GROUP_i]);
    v->i[VR_contact] = me->resting;
    v->r[VR_v_impact] = me->v_impact;
    memcpy(&v->r[GROUP_temperatures], me->x + 12, N_COILS * sizeof(double));   /* T */
    memcpy(&v->r[GROUP_qd], me->x + 6, 6 * sizeof(double));
    plant_me_derivatives(me, pl, dx);
    memcpy(&v->r[GROUP_der_qd], dx + 6, 6 * sizeof(double));
    memcpy(&v->r[GROUP_der_T], dx + 12, N_COILS * sizeof(double));
    memcpy(&v->r[GROUP_i_coil], me->x + 24, N_COILS * sizeof(double));
    memcpy(&v->r[GROUP_der_i_coil], dx + 24, N_COILS * sizeof(double));
    plant_me_indicators(me, pl, &v->r[GROUP_indicators]);
}

int model_initialize(Values *v, void *state, char *msg) {
    MeState *s = state;
    char why[MESSAGE_MAX];
    if (plant_cs_initialize(v, &s->cs, msg)) return 1;      /* the CS model file's State */
    if (plant_me_init(&s->me, &s->cs.plant, v->r[VR_amp_sample], why)) {
        if (snprintf(msg, MESSAGE_MAX, "MaglevPlanarMotorME: %s", why) >= MESSAGE_MAX)
            msg[MESSAGE_MAX - 1] = '\0';
        return 1;
    }
    s->h.mode = ME_EVENT_MODE;
    publish_me(v, s);
    return 0;
}

int model_do_step(Values *v, void *state, double t, double h, char *msg) {
    (void)v; (void)state; (void)t; (void)h;
    snprintf(msg, MESSAGE_MAX, "MaglevPlanarMotorME is a Model Exchange FMU: no doStep (the "
             "co-simulation plant is MaglevPlanarMotor.fmu)");
    return 1;
}

void model_me_set_time(void *state, double t) { ((MeState *)state)->me.time = t; }

void model_me_get_states(void *state, double x[ME_STATES]) {
    memcpy(x, ((MeState *)state)->me.x, ME_STATES * sizeof(double));
}

void model_me_set_states(void *state, const double x[ME_STATES]) {
    memcpy(((MeState *)state)->me.x, x, ME_STATES * sizeof(double));
}

void model_me_outputs(Values *v, void *state) { publish_me(v, state); }

void model_me_nominals(double x[ME_STATES]) {
    int j;       /* the solver's absolute tolerance is rtol times these */
    for (j = 0; j < 6; j++) { x[j] = 1e-3; x[6 + j] = 1e-2; }   /* m, rad; m/s, rad/s */
    for (j = 12; j < 24; j++) x[j] = 300.0;                     /* K */
    for (j = 24; j < ME_STATES; j++) x[j] = 1.0;                /* A */
}

int model_me_derivatives(Values *v, void *state, double dx[ME_STATES], char *msg) {
    MeState *s = state;
    (void)msg;
    memcpy(s->me.i_cmd, &v->r[GROUP_i_cmd], sizeof s->me.i_cmd);
    plant_me_derivatives(&s->me, &s->cs.plant, dx);
    return 0;
}

int model_me_indicators(Values *v, void *state, double z[ME_INDICATORS], char *msg) {
    MeState *s = state;
    (void)msg;
    memcpy(s->me.i_cmd, &v->r[GROUP_i_cmd], sizeof s->me.i_cmd);
    plant_me_indicators(&s->me, &s->cs.plant, z);
    return 0;
}

int model_me_event(Values *v, void *state, int *states_changed, int *next_defined,
                   double *next_time, char *msg) {
    MeState *s = state;
    char why[MESSAGE_MAX];
    memcpy(s->me.i_cmd, &v->r[GROUP_i_cmd], sizeof s->me.i_cmd);
    if (domain_current_error(&v->r[GROUP_i_cmd], why)) return me_failed(msg, s->me.time, why);
    *states_changed = plant_me_event_update(&s->me, &s->cs.plant);
    *next_defined = plant_me_next_sample(&s->me, &s->cs.plant, next_time);
    publish_me(v, s);
    s->h.stale = 0;
    return 0;
}

int model_me_step_done(Values *v, void *state, char *msg) {
    MeState *s = state;
    char why[MESSAGE_MAX];
    publish_me(v, s);                 /* also puts x into the mover, which the check reads */
    s->h.stale = 0;
    if (plant_domain_error(&s->cs.plant, why)) return me_failed(msg, s->me.time, why);
    return 0;
}
