/*
 * A naive takeoff/landing controller "from another vendor", in C: while `levitate` it
 * commands the coil currents for the desired gap z_ce, otherwise none (what the project's
 * DesiredGapController does). The currents for z_ce (Eqs 1-4) are start values of the
 * parameters i_on_A1..i_on_D3, computed in Python by the test's build; the FMU refuses a
 * z_ce other than the one they were computed for (Z_CE_BUILT, a -D of the build).
 * Ports as in the project's controller contract: P_z, levitate in; i_A1..i_D3, mode, z_cf,
 * t_run, F_z_cmd out (a build may leave ports out, to test what a master says then).
 */
#include <math.h>

#include "NaiveController_vars.h"
#include "vendor_fmu.h"

#ifndef Z_CE_BUILT
#error "build with -DZ_CE_BUILT=<z_ce the currents were computed for>"
#endif

#define N_COILS 12
static const int ON[N_COILS] = {VR_i_on_A1, VR_i_on_A2, VR_i_on_A3, VR_i_on_B1, VR_i_on_B2,
                                VR_i_on_B3, VR_i_on_C1, VR_i_on_C2, VR_i_on_C3, VR_i_on_D1,
                                VR_i_on_D2, VR_i_on_D3};
static const int OUT[] = {OUT_CURRENTS};   /* the i_* outputs this build has */

static int model_exit_init(Model *m) {
    if (m->r[VR_z_ce] != Z_CE_BUILT) {
        say(m, fmi2Error, "NaiveController: built for z_ce = %.17g m, got z_ce = %.17g m",
            (double)Z_CE_BUILT, m->r[VR_z_ce]);
        return 1;
    }
    m->r[VR_z_cf] = m->r[VR_z_ce];
    m->r[VR_t_run] = 0.0;
    return 0;
}

static int model_step(Model *m, double t, double h) {
    (void)t; (void)h;
    int on = m->b[VR_levitate];
    for (size_t j = 0; j < sizeof OUT / sizeof OUT[0]; j++)
        m->r[OUT[j]] = on ? m->r[ON[j]] : 0.0;
    m->i[VR_mode] = on ? 2 : 0;   /* 2 hovering, 0 landed */
#ifdef VR_F_z_cmd
    m->r[VR_F_z_cmd] = on ? m->r[VR_F_hover] : 0.0;
#endif
    return 0;
}

static void model_terminate(Model *m) { (void)m; }
