/*
 * Stopper: counts time (output y = t after each step) and, from the step that starts at or
 * after its parameter t_event, answers fmi2DoStep the way its Integer parameter `behaviour`
 * says: 0 fmi2Discard with fmi2Terminated = true (it asks to end the simulation),
 * 1 fmi2Discard without terminating (a step it cannot take), 2 fmi2Warning (and goes on),
 * 3 fmi2Pending (an asynchronous step nobody asked for), 4 takes the step and then asks to end
 * the simulation (fmi2Discard with fmi2Terminated = true, lastSuccessfulTime = t + h: as the
 * Reference-FMUs' Stair does when its counter is full). For the master's status tests.
 */
#include "Stopper_vars.h"
#include "vendor_fmu.h"

static int model_exit_init(Model *m) { (void)m; return 0; }

static int model_step(Model *m, double t, double h) {
    int b = m->i[VR_behaviour];
    if (t + 1e-12 < m->r[VR_t_event]) {
        m->r[VR_y] = t + h;
        return 0;
    }
    if (b == 0) {
        m->terminated = 1;
        m->step_status = fmi2Discard;
        say(m, fmi2Discard, "Stopper: end of the simulation requested at t = %g", t);
    } else if (b == 1) {
        m->step_status = fmi2Discard;
        say(m, fmi2Discard, "Stopper: cannot take the step from t = %g", t);
    } else if (b == 2) {
        m->r[VR_y] = t + h;
        m->step_status = fmi2Warning;
        say(m, fmi2Warning, "Stopper: a warning at t = %g", t);
    } else if (b == 4) {
        m->r[VR_y] = t + h;
        m->terminated = 1;
        m->step_status = fmi2Discard;
        m->last_time = t + h;       /* the step is done: it is the last one */
        say(m, fmi2Discard, "Stopper: took the step from t = %g, the simulation ends", t);
    } else {
        m->step_status = fmi2Pending;
    }
    return 0;
}

static void model_terminate(Model *m) { (void)m; }
