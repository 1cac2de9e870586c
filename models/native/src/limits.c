#include "limits.h"

#include <math.h>

#include "params.h"

int check_limit(double i_max, char *msg) { return check_positive("i_max", i_max, msg); }

int limit_command(double currents[12], double *F_z, double i_max) {
    double peak = 0.0, scale;
    int j;
    for (j = 0; j < 12; j++) {
        double a;
        if (!isfinite(currents[j])) {
            for (j = 0; j < 12; j++) currents[j] = 0.0;
            *F_z = 0.0;
            return 1;
        }
        a = fabs(currents[j]);
        if (a > peak) peak = a;
    }
    if (peak <= i_max) return 0;
    scale = i_max / peak;
    for (j = 0; j < 12; j++) currents[j] = currents[j] * scale;
    *F_z = *F_z * scale;
    return 1;
}
