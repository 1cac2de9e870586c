#include "controller.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "limits.h"
#include "message.h"
#include "params.h"

static int check_commutation(const Commutation *com, char *msg) {
    return check_positive("tau", com->tau, msg) || check_non_zero("K_f0", com->K_f0, msg) ||
           check_non_zero("K3", com->K3, msg);
}

int false_gap_init(Logic *lg, double z_ce, double P_zmin, double dT_frac, double m, double g,
                   const Commutation *com, double t_c, double power_err, double i_max,
                   char *msg) {
    if (check_positive("z_ce", z_ce, msg) || check_positive("P_zmin", P_zmin, msg) ||
        check_positive("dT_frac", dT_frac, msg) || check_positive("m", m, msg) ||
        check_positive("g", g, msg) || check_non_negative("t_c", t_c, msg) ||
        check_non_negative("power_err", power_err, msg) || check_commutation(com, msg) ||
        check_limit(i_max, msg))
        return 1;
    memset(lg, 0, sizeof *lg);
    lg->z_ce = z_ce;
    lg->P_zmin = P_zmin;
    lg->plan = plan(z_ce, dT_frac, com->tau, m, g);
    lg->P_zt = power_accuracy(power_err, lg->plan.P_zmax);
    lg->F_z = m * g;
    coil_currents(com, lg->F_z, lg->plan.z_cf, lg->i_rise);
    coil_currents(com, lg->F_z, z_ce, lg->i_hover);
    lg->F_rise = lg->F_hover = lg->F_z;
    lg->sat_rise = limit_command(lg->i_rise, &lg->F_rise, i_max);
    lg->sat_hover = limit_command(lg->i_hover, &lg->F_hover, i_max);
    lg->mode = LANDED;
    return check_conditions(lg->plan.t_run, lg->plan.dT, t_c, lg->P_zt, P_zmin,
                            lg->plan.P_zmax, msg) != 0;
}

int desired_gap_init(Logic *lg, double z_ce, double m, double g, const Commutation *com,
                     double i_max, char *msg) {
    if (check_positive("z_ce", z_ce, msg) || check_positive("m", m, msg) ||
        check_positive("g", g, msg) || check_commutation(com, msg) || check_limit(i_max, msg))
        return 1;
    memset(lg, 0, sizeof *lg);
    lg->naive = 1;
    lg->z_ce = z_ce;
    lg->F_z = m * g;
    coil_currents(com, lg->F_z, z_ce, lg->i_hover);
    lg->F_hover = lg->F_z;
    lg->sat_hover = limit_command(lg->i_hover, &lg->F_hover, i_max);
    lg->mode = LANDED;
    return 0;
}

/* the window rule: [t_run - dT, t_run + dT] with |P_z| <= P_zmin, or past its end */
static int switch_now(const Logic *lg, double t, double P_z) {
    double s = t - lg->t_start;
    const Plan *p = &lg->plan;
    return s >= p->t_run + p->dT || (s >= p->t_run - p->dT && fabs(P_z) <= lg->P_zmin);
}

int logic_update(Logic *lg, double t, double P_z, int levitate) {
    if (lg->naive) {
        lg->mode = levitate ? HOVERING : LANDED;
    } else if (lg->mode == LANDED && levitate) {
        lg->mode = RISING;
        lg->t_start = t;
    } else if (lg->mode == HOVERING && !levitate) {
        lg->mode = DESCENDING;
        lg->t_start = t;
    } else if (lg->mode == RISING && switch_now(lg, t, P_z)) {
        lg->mode = HOVERING;
    } else if (lg->mode == DESCENDING && switch_now(lg, t, P_z)) {
        lg->mode = LANDED;
    }
    return lg->mode;
}

void logic_currents(const Logic *lg, double out[12]) {
    const double *src = NULL;
    int j;
    if (lg->mode == HOVERING) src = lg->i_hover;
    else if (lg->mode == RISING || lg->mode == DESCENDING) src = lg->i_rise;
    for (j = 0; j < 12; j++) out[j] = src ? src[j] : 0.0;
}

double logic_force_command(const Logic *lg) {
    if (lg->mode == HOVERING) return lg->F_hover;
    return lg->mode == LANDED ? 0.0 : lg->F_rise;
}

int logic_saturated(const Logic *lg) {
    if (lg->mode == HOVERING) return lg->sat_hover;
    return lg->mode == LANDED ? 0 : lg->sat_rise;
}
