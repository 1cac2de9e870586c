/*
 * Chooser: FMI 2 Enumerations as another tool writes them. Its parameter `shape` (type Shape:
 * constant = 1, ramp = 2, square = 5) picks y at the end of each step: 1, t, or +-1 of period
 * 0.2 s; its input `level` (type Level: low 1, middle 2, high 3) comes out as `level_out`. A
 * shape that is no item's value is refused at fmi2ExitInitializationMode.
 */
#include <math.h>

#include "Chooser_vars.h"
#include "vendor_fmu.h"

static int model_exit_init(Model *m) {
    int s = m->i[VR_shape];
    if (s != 1 && s != 2 && s != 5) {
        say(m, fmi2Error, "Chooser: shape = %d is not 1 (constant), 2 (ramp) or 5 (square)", s);
        return 1;
    }
    m->i[VR_level_out] = m->i[VR_level];
    return 0;
}

static int model_step(Model *m, double t, double h) {
    double te = t + h;
    int s = m->i[VR_shape];
    m->r[VR_y] = s == 1 ? 1.0 : s == 2 ? te : (fmod(floor(te / 0.1 + 1e-9), 2.0) ? -1.0 : 1.0);
    m->i[VR_level_out] = m->i[VR_level];
    return 0;
}

static void model_terminate(Model *m) { (void)m; }
