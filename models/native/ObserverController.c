/* Takeoff/landing controller FMU, native flavour: the search-coil flux observer of issue 14
 * (src/observer.c). Its variables are declared in models/interface.py. */
#include <stdio.h>

#include "model.h"
#include "observer.h"
#include "ranges.h"

typedef struct { ObserverLogic logic; } State;
const size_t MODEL_STATE_SIZE = sizeof(State);

static void outputs(Values *v, const ObserverLogic *lg) {
    int j;
    v->i[VR_mode] = lg->mode;
    v->i[VR_phase] = lg->phase;
    for (j = 0; j < 12; j++) v->r[GROUP_currents + j] = lg->i[j];
    v->r[VR_F_z_cmd] = lg->F;
    v->r[VR_z_cf] = lg->z >= 0.0 ? lg->z : 0.0;
    v->r[VR_t_run] = lg->s.T_rise;
    v->r[VR_z_hat] = lg->z;
    v->r[VR_v_hat] = lg->v;
    v->r[VR_z_ref] = lg->z_ref;
    v->r[VR_K_hat] = lg->obs.K_hat;
    v->r[VR_R_hat] = lg->obs.R_hat;
    v->i[VR_saturated] = lg->saturated;
}

/* the planar sensors' reading (inputs x_sensor, y_sensor) from where they read 0 (x_hat,
 * y_hat); observer_set_position changes nothing while the position stays */
static void read_position(const Values *v, ObserverLogic *lg) {
    observer_set_position(lg, lg->s.x_hat + v->r[VR_x_sensor], lg->s.y_hat + v->r[VR_y_sensor]);
}

int model_initialize(Values *v, void *state, char *msg) {
    State *st = state;
    ObserverSettings s;
    char why[MESSAGE_MAX] = "";
    s.z_ce = v->r[VR_z_ce];
    s.m = v->r[VR_m];
    s.g = v->r[VR_g];
    s.tau = v->r[VR_tau];
    s.K_f0 = v->r[VR_K_f0];
    s.K2 = v->r[VR_K2];
    s.K3 = v->r[VR_K3];
    s.x_hat = v->r[VR_x_hat];
    s.y_hat = v->r[VR_y_hat];
    s.R_nom = v->r[VR_R_nom];
    s.identify = v->i[VR_identify];
    s.T_rise = v->r[VR_T_rise];
    s.T_descent = v->r[VR_T_descent];
    s.z_approach = v->r[VR_z_approach];
    s.v_approach = v->r[VR_v_approach];
    s.f_bw = v->r[VR_f_bw];
    s.T_id = v->r[VR_T_id];
    s.T_K = v->r[VR_T_K];
    s.T_settle = v->r[VR_T_settle];
    s.T_hold = v->r[VR_T_hold];
    s.ramp_start = v->r[VR_ramp_start];
    s.ramp_rate = v->r[VR_ramp_rate];
    s.ramp_end = v->r[VR_ramp_end];
    s.z_lift = v->r[VR_z_lift];
    s.t_contact = v->r[VR_t_contact];
    s.T_v = v->r[VR_T_v];
    s.T_off = v->r[VR_T_off];
    s.meas_err = v->r[VR_meas_err];
    s.adc_bits = v->i[VR_adc_bits];
    s.adc_fs_u = v->r[VR_adc_fs_u];
    s.adc_fs_i = v->r[VR_adc_fs_i];
    s.adc_fs_search = v->r[VR_adc_fs_search];
    s.adc_noise = v->r[VR_adc_noise];
    s.seed = v->i[VR_seed];
    s.i_max = v->r[VR_i_max];
    s.attitude = v->i[VR_attitude];
    s.f_att = v->r[VR_f_att];
    s.Ixx = v->r[VR_Ixx];
    s.Iyy = v->r[VR_Iyy];
    s.Izz = v->r[VR_Izz];
    s.t_still = v->r[VR_t_still];
    s.identify_mass = v->i[VR_identify_mass];
    s.T_mass = v->r[VR_T_mass];
    s.T_correct = v->r[VR_T_correct];
    s.offset_u = v->r[VR_offset_u];
    s.offset_i = v->r[VR_offset_i];
    s.T_cal = v->r[VR_T_cal];
    s.L_nom = v->r[VR_L_nom];
    s.M_adjacent_nom = v->r[VR_M_adjacent_nom];
    s.M_outer_nom = v->r[VR_M_outer_nom];
    s.T_rate = v->r[VR_T_rate];
    s.coil_thermal = v->i[VR_coil_thermal];
    s.alpha_R = v->r[VR_alpha_R];
    s.C_th = v->r[VR_C_th];
    s.R_th = v->r[VR_R_th];
    s.T_mover = v->r[VR_T_mover];
    s.f_att_i = v->r[VR_f_att_i];
    s.search_Ri = v->i[VR_search_Ri];
    s.search_weights = v->i[VR_search_weights];
    if (observer_init(&st->logic, &s, why)) {
        snprintf(msg, MESSAGE_MAX, "ObserverController: %s", why);
        return 1;
    }
    read_position(v, &st->logic);
    outputs(v, &st->logic);
    return check_ranges(v, msg);
}

int model_do_step(Values *v, void *state, double t, double h, char *msg) {
    State *st = state;
    (void)msg;
    read_position(v, &st->logic);
    observer_update(&st->logic, t, &v->r[GROUP_u], &v->r[GROUP_i_meas], v->i[VR_levitate], h);
    outputs(v, &st->logic);
    return 0;
}
