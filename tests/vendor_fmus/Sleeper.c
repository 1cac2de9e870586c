/*
 * Sleeper: a slow FMU for the interruption tests. Each doStep sleeps `sleep_us`
 * microseconds and sets y = t + h; at step `crash_at` (counting from 0; -1: never) it
 * crashes the process (SIGSEGV, as a broken FMU would); at fmi2Terminate it writes "ended"
 * to the file named by `marker` (if not empty), so a test can see the FMU was terminated.
 */
#define _POSIX_C_SOURCE 200809L
#include <signal.h>
#include <time.h>

#include "Sleeper_vars.h"
#include "vendor_fmu.h"

static int model_exit_init(Model *m) { (void)m; return 0; }

static int model_step(Model *m, double t, double h) {
    struct timespec ts;
    long us = (long)m->r[VR_sleep_us];
    if (m->i[VR_crash_at] >= 0 && m->k == m->i[VR_crash_at]) raise(SIGSEGV);
    ts.tv_sec = us / 1000000;
    ts.tv_nsec = (us % 1000000) * 1000;
    nanosleep(&ts, NULL);
    m->r[VR_y] = t + h;
    return 0;
}

static void model_terminate(Model *m) {
    if (m->s[VR_marker][0]) {
        FILE *f = fopen(m->s[VR_marker], "w");
        if (f) {
            fputs("ended\n", f);
            fclose(f);
        }
    }
}
