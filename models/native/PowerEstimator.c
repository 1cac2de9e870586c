/* Power estimator FMU, native flavour: FMI variables <-> the meter of src/power.c.
 * Its variables are declared in models/interface.py (generated into variables.h). */
#include <stdio.h>

#include "model.h"
#include "power.h"
#include "ranges.h"

typedef struct { PowerMeter meter; } State;
const size_t MODEL_STATE_SIZE = sizeof(State);

int model_initialize(Values *v, void *state, char *msg) {
    State *s = state;
    MeterOptions o;
    SensingOptions so = SENSING_DEFAULTS;
    char why[MESSAGE_MAX] = "";
    if (check_choices(v, msg)) return 1;     /* CHOICE_NAME below needs a valid value */
    o.R_hat = v->r[VR_R_hat];
    o.model = CHOICE_NAME(v, error_model);
    o.power_err = v->r[VR_power_err];
    o.sigma_u = v->r[VR_sigma_u];
    o.sigma_i = v->r[VR_sigma_i];
    o.lsb_u = v->r[VR_lsb_u];
    o.lsb_i = v->r[VR_lsb_i];
    o.window = v->i[VR_window];
    o.seed = v->i[VR_seed];
    so.L_hat = v->r[VR_L_hat];
    so.adc_bits_u = v->i[VR_adc_bits_u];
    so.adc_bits_i = v->i[VR_adc_bits_i];
    so.adc_fs_u = v->r[VR_adc_fs_u];
    so.adc_fs_i = v->r[VR_adc_fs_i];
    so.adc_noise_u = v->r[VR_adc_noise_u];
    so.adc_noise_i = v->r[VR_adc_noise_i];
    so.adc_samples = v->i[VR_adc_samples];
    so.offset_u = v->r[VR_offset_u];
    so.offset_i = v->r[VR_offset_i];
    so.offset_u_common = v->r[VR_offset_u_common];
    if (power_meter_init_sensing(&s->meter, &o, &so, why)) {
        snprintf(msg, MESSAGE_MAX, "PowerEstimator: %s", why);
        return 1;
    }
    return check_ranges(v, msg);
}

int model_do_step(Values *v, void *state, double t, double h, char *msg) {
    State *s = state;
    double P[3];
    (void)t; (void)msg;
    power_meter_measure_h(&s->meter, &v->r[GROUP_u], &v->r[GROUP_i], h, P);
    v->r[VR_P_z] = P[0];
    v->r[VR_P_elec] = P[1];
    v->r[VR_P_R] = P[2];
    return 0;
}
