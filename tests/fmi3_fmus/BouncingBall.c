/*
 * BouncingBall: a ball falls from height h under gravity g and bounces on the floor h = 0,
 * leaving it with -e times its impact speed; below the speed v_min it stays on the floor.
 *     dh/dt = v,  dv/dt = -g;   at h = 0 with v < 0:  v := -e v  (h := 0)
 * A co-simulation FMU without event mode handles the state event inside fmi3DoStep: the
 * step is cut at the impact, found by bisection on the event indicator h, the velocity
 * reversed, and the rest of the step integrated from there (as often as the ball bounces
 * within one step). Between impacts the flow is integrated exactly (constant acceleration).
 */
#include <math.h>

#include "model.h"

typedef struct { int resting; } State;

size_t model_state_size(void) { return sizeof(State); }

int model_exit_initialization(Instance *m) {
    if (!(F64(m, g) > 0.0)) { fmu_error(m, "g = %g: must be > 0", F64(m, g)); return -1; }
    if (!(F64(m, e) >= 0.0 && F64(m, e) <= 1.0)) {
        fmu_error(m, "e = %g: must be in [0, 1]", F64(m, e));
        return -1;
    }
    if (!(F64(m, v_min) > 0.0)) {
        /* with v_min = 0 the impacts accumulate (Zeno): infinitely many in finite time */
        fmu_error(m, "v_min = %g: must be > 0", F64(m, v_min));
        return -1;
    }
    if (!(F64(m, h) >= 0.0)) { fmu_error(m, "h = %g: must be >= 0", F64(m, h)); return -1; }
    I32(m, bounces) = 0;
    ((State *)m->state)->resting = 0;
    return 0;
}

void model_inputs_changed(Instance *m) { (void)m; }

/* the exact flow over tau: the event indicator h and the velocity */
static double height_after(const Instance *m, double tau) {
    return F64(m, h) + F64(m, v) * tau - 0.5 * F64(m, g) * tau * tau;
}

static void advance(Instance *m, double tau) {
    F64(m, h) = height_after(m, tau);
    F64(m, v) -= F64(m, g) * tau;
}

/* the impact time in (0, b], where height_after(0) >= 0 > height_after(b). The height is a
 * concave parabola, so {tau in [0, b]: h(tau) >= 0} is one interval [0, tau*] and
 * bisection on the sign finds its end (also when h(0) = 0 just after an impact). */
static double impact_time(const Instance *m, double b) {
    double a = 0.0;
    int k;
    for (k = 0; k < 200 && b - a > 1e-15 * (1.0 + b); k++) {
        double c = 0.5 * (a + b);
        if (height_after(m, c) >= 0.0) a = c; else b = c;
    }
    return b;
}

int model_do_step(Instance *m, double t, double h, Step *s) {
    State *st = m->state;
    double done = 0.0;
    (void)s;
    while (!st->resting && done < h) {
        double rest = h - done, tau;
        if (height_after(m, rest) >= 0.0) {   /* concave: no crossing inside either */
            advance(m, rest);
            break;
        }
        tau = impact_time(m, rest);
        advance(m, tau);
        done += tau;
        F64(m, h) = 0.0;
        F64(m, v) = -F64(m, e) * F64(m, v);
        I32(m, bounces) += 1;
        fmu_event(m, "impact %d at t = %.17g, leaving with v = %.17g m/s",
                  (int)I32(m, bounces), t + done, F64(m, v));
        if (F64(m, v) < F64(m, v_min)) {
            st->resting = 1;
            F64(m, v) = 0.0;
            fmu_event(m, "at rest on the floor from t = %.17g", t + done);
        }
    }
    if (st->resting) { F64(m, h) = 0.0; F64(m, v) = 0.0; }
    return 0;
}
