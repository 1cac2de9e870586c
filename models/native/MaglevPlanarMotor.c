/* Plant FMU, native flavour: FMI variables <-> the plant of src/plant.c (no physics here).
 * Its variables are declared in models/interface.py (generated into variables.h). */
#include <stdio.h>
#include <string.h>

#include "domain.h"
#include "model.h"
#include "plant.h"
#include "power.h"
#include "ranges.h"

typedef struct { Plant plant; ReadingOffsets offsets; } State;
const size_t MODEL_STATE_SIZE = sizeof(State);

static void publish(Values *v, State *s) {
    Plant *pl = &s->plant;
    double twist[6];
    mover_twist(&pl->mover, twist);
    memcpy(&v->r[GROUP_pose], pl->mover.q, sizeof pl->mover.q);
    memcpy(&v->r[GROUP_rates], twist, sizeof twist);
    memcpy(&v->r[GROUP_u], pl->u, sizeof pl->u);
    memcpy(&v->r[GROUP_i], pl->i, sizeof pl->i);
    reading_offsets_apply(&s->offsets, 12, &v->r[GROUP_u], &v->r[GROUP_i]);   /* the drives' */
    memcpy(&v->r[GROUP_wrench], pl->wrench, sizeof pl->wrench);
    v->i[VR_contact] = plant_contact(pl);
    v->r[VR_v_impact] = pl->mover.v_impact;
    memcpy(&v->r[GROUP_temperatures], pl->T, sizeof pl->T);
}

int model_initialize(Values *v, void *state, char *msg) {
    State *s = state;
    MotorParams p;
    Body b;
    PlantOptions o;
    char why[MESSAGE_MAX] = "";
    double com[3], foot[2];
    int j;
    if (check_choices(v, msg)) return 1;     /* CHOICE_NAME below needs a valid value */
    p.tau = v->r[VR_tau]; p.K_f0 = v->r[VR_K_f0]; p.K2 = PAPER_K2; p.K3 = PAPER_K3;   /* not plant parameters: the defaults */
    p.m = v->r[VR_m]; p.g = v->r[VR_g]; p.R = v->r[VR_R]; p.n_turns = v->i[VR_n_turns];
    p.h_coil = v->r[VR_h_coil]; p.L_side = v->r[VR_L_side]; p.c_bundle = v->r[VR_c_bundle];
    p.side_spacing = v->r[VR_side_spacing]; p.Y0 = v->r[VR_Y0]; p.X0 = v->r[VR_X0];
    p.Ixx = v->r[VR_Ixx]; p.Iyy = v->r[VR_Iyy]; p.Izz = v->r[VR_Izz];
    p.field_model = FIELD_FIRST_HARMONIC; p.coil_model = COIL_BARS;   /* set from the names */
    p.halbach_order = v->i[VR_halbach_order];
    b.m = p.m; b.g = p.g;
    b.inertia[0] = p.Ixx; b.inertia[1] = p.Iyy; b.inertia[2] = p.Izz;
    for (j = 0; j < 6; j++) b.free[j] = v->i[VR_free_x + j] != 0;
    b.restitution = v->r[VR_restitution];
    com[0] = v->r[VR_com_x]; com[1] = v->r[VR_com_y]; com[2] = v->r[VR_com_z];
    foot[0] = v->r[VR_foot_x]; foot[1] = v->r[VR_foot_y];
    plant_options_default(&o);
    o.inductance = v->r[VR_L_coil];
    o.amp_err = v->r[VR_amp_err];
    o.amp_dist = CHOICE_NAME(v, amp_err_dist);
    o.amp_per_coil = v->i[VR_amp_err_per_coil];
    o.seed = v->i[VR_seed];
    o.n_sub = v->i[VR_n_sub];
    o.h_max = v->r[VR_h_max];
    o.amplifier = CHOICE_NAME(v, amplifier);
    o.M_adjacent = v->r[VR_M_adjacent]; o.M_outer = v->r[VR_M_outer];
    o.M_units = v->i[VR_M_units] != 0;
    o.loop.loop_rate = v->r[VR_loop_rate]; o.loop.bandwidth = v->r[VR_loop_bandwidth];
    o.loop.U_max = v->r[VR_U_max]; o.loop.gain_err = v->r[VR_gain_err];
    o.loop.offset_err = v->r[VR_offset_err]; o.loop.noise_rms = v->r[VR_noise_rms];
    o.loop.noise_bandwidth = v->r[VR_noise_bandwidth];
    o.temps.enabled = v->i[VR_thermal] != 0; o.temps.alpha_R = v->r[VR_alpha_R];
    o.temps.T_coil0 = v->r[VR_T_coil0]; o.temps.T_mover = v->r[VR_T_mover];
    o.temps.C_th = v->r[VR_C_th]; o.temps.R_th = v->r[VR_R_th];
    o.temps.beta_Kf = v->r[VR_beta_Kf]; o.temps.T_magnet0 = v->r[VR_T_magnet0];
    o.temps.T_magnet_ref = v->r[VR_T_magnet_ref];
    o.temps.T_magnet_drift = v->r[VR_T_magnet_drift];
    if (motor_params_check(&p, why) ||
        motor_params_set_models(&p, CHOICE_NAME(v, field_model), CHOICE_NAME(v, coil_model),
                                why) ||
        plant_init(&s->plant, &p, &b, &v->r[VR_x0], &o, why) ||
        mover_set_mass(&s->plant.mover, com, foot, why) ||
        mover_set_friction(&s->plant.mover, v->r[VR_mu_static], v->r[VR_mu_kinetic], why) ||
        reading_offsets_init(&s->offsets, 12, v->r[VR_offset_u], v->r[VR_offset_i],
                             v->r[VR_offset_u_common], o.seed, STREAM_PLANT_OFFSET, why)) {
        snprintf(msg, MESSAGE_MAX, "MaglevPlanarMotor: %s", why);
        return 1;
    }
    if (plant_domain_error(&s->plant, why)) {
        if (snprintf(msg, MESSAGE_MAX, "MaglevPlanarMotor: initial pose: %s", why)
            >= MESSAGE_MAX)
            msg[MESSAGE_MAX - 1] = '\0';
        return 1;
    }
    if (check_ranges(v, msg)) return 1;
    publish(v, s);
    return 0;
}

/* "MaglevPlanarMotor: at t = <t> s: <why>" (a longer message is cut at MESSAGE_MAX) */
static int step_failed(char *msg, double t, const char *why) {
    if (snprintf(msg, MESSAGE_MAX, "MaglevPlanarMotor: at t = %.9g s: %s", t, why) >= MESSAGE_MAX)
        msg[MESSAGE_MAX - 1] = '\0';
    return 1;
}

int model_do_step(Values *v, void *state, double t, double h, char *msg) {
    State *s = state;
    char why[MESSAGE_MAX];
    if (domain_current_error(&v->r[GROUP_i_cmd], why) || plant_step_error(&s->plant, h, why))
        return step_failed(msg, t, why);
    plant_step(&s->plant, &v->r[GROUP_i_cmd], h);
    publish(v, s);
    if (plant_domain_error(&s->plant, why))    /* src/domain.c: where the model holds */
        return step_failed(msg, t + h, why);
    return 0;
}
