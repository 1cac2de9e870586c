/*
 * Recorder: writes its Real input `u` at full precision to the file named by its String
 * parameter `file`, one line "k t u" per doStep (the value the master gave it for t_k), and
 * a last line at fmi2Terminate. With it, a host that logs values with few digits (the ecos
 * CLI writes "%f") can still be compared with another to 1e-12.
 */
#include "Recorder_vars.h"
#include "vendor_fmu.h"

static int model_exit_init(Model *m) {
    FILE *f = fopen(m->s[VR_file], "w");
    if (!f) {
        say(m, fmi2Error, "Recorder: cannot open %s for writing", m->s[VR_file]);
        return 1;
    }
    m->user = f;
    return 0;
}

static int model_step(Model *m, double t, double h) {
    (void)h;
    fprintf((FILE *)m->user, "%ld %.17g %.17g\n", m->k, t, m->r[VR_u]);
    return 0;
}

static void model_terminate(Model *m) {
    if (!m->user) return;
    fprintf((FILE *)m->user, "%ld end %.17g\n", m->k, m->r[VR_u]);
    fclose((FILE *)m->user);
    m->user = NULL;
}
