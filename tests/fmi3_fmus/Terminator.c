/*
 * Terminator: counts its steps and asks the importer to end the simulation
 * (terminateSimulation = fmi3True out of fmi3DoStep) once it reaches t_stop. When the
 * importer allows early return and t_stop falls inside a step, the step ends at t_stop
 * (earlyReturn, lastSuccessfulTime = t_stop); otherwise the step that reaches or passes
 * t_stop is completed and is the last one.
 */
#include <math.h>

#include "model.h"

size_t model_state_size(void) { return 0; }

int model_exit_initialization(Instance *m) {
    if (!isfinite(F64(m, t_stop))) {
        fmu_error(m, "t_stop = %g: must be finite", F64(m, t_stop));
        return -1;
    }
    F64(m, time_reached) = m->time;
    I32(m, steps) = 0;
    return 0;
}

void model_inputs_changed(Instance *m) { (void)m; }

int model_do_step(Instance *m, double t, double h, Step *s) {
    double t_stop = F64(m, t_stop), eps = 1e-9 * (1.0 + fabs(t_stop));
    if (t + h >= t_stop - eps) {   /* the sum of the importer's steps may miss by ulps */
        s->terminate = 1;
        if (s->early_return_allowed && t_stop > t && t + h > t_stop + eps) s->t_reached = t_stop;
        fmu_event(m, "t_stop = %.17g reached: terminating at t = %.17g", t_stop, s->t_reached);
    }
    F64(m, time_reached) = s->t_reached;
    I32(m, steps) += 1;
    return 0;
}
