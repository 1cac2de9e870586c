/* Flat entry points for the field and coil options (tests/test_native_field.py): the plane
 * waves of the field models and the wrench basis of either coil model, any number of waves. */
#include "testapi.h"
#include "wrench.h"

static Geometry geo;   /* large: not on the stack */

/* w, b (M, 3) complex as re/im pairs; returns M */
API int t_waves(const double *p, double *w, double *b) {
    MotorParams m = params_of(p);
    int j, a;
    geometry_init(&geo, &m);
    for (j = 0; j < geo.n_waves; j++)
        for (a = 0; a < 3; a++) {
            w[(j * 3 + a) * 2] = geo.w[j][a].re; w[(j * 3 + a) * 2 + 1] = geo.w[j][a].im;
            b[(j * 3 + a) * 2] = geo.b[j][a].re; b[(j * 3 + a) * 2 + 1] = geo.b[j][a].im;
        }
    return geo.n_waves;
}

/* G (M, 6, 12) complex as re/im pairs: out[((m*6 + k)*12 + j)*2 + {0, 1}]; returns M */
API int t_wrench_basis_any(const double *p, const double *attitude, double *out) {
    MotorParams m = params_of(p);
    static cplx G[MAX_WAVES][6][N_COILS];
    double R[3][3];
    int a, k, j;
    geometry_init(&geo, &m);
    rotation(attitude[0], attitude[1], attitude[2], R);
    wrench_basis(&geo, R, G);
    for (a = 0; a < geo.n_waves; a++)
        for (k = 0; k < 6; k++)
            for (j = 0; j < N_COILS; j++) {
                out[((a * 6 + k) * N_COILS + j) * 2] = G[a][k][j].re;
                out[((a * 6 + k) * N_COILS + j) * 2 + 1] = G[a][k][j].im;
            }
    return geo.n_waves;
}

/* the held-attitude wrench of currents i at n positions p (n, 3), attitude fixed: out (n, 6) */
API void t_wrench_held(const double *p, const double *attitude, const double *i,
                       const double *pos, int n, double *out) {
    MotorParams m = params_of(p);
    static WrenchModel wm;
    static cplx Gi[MAX_WAVES][6];
    int a, k, j, s;
    wrench_model_init(&wm, &m);
    wrench_model_basis(&wm, attitude);
    for (a = 0; a < wm.geo.n_waves; a++)
        for (k = 0; k < 6; k++) {
            cplx t = c_make(0, 0);
            for (j = 0; j < N_COILS; j++) t = c_add(t, c_scale(i[j], wm.G[a][k][j]));
            Gi[a][k] = t;
        }
    for (s = 0; s < n; s++) wrench_held(&wm.geo, &Gi[0][0], pos + 3 * s, 6, out + 6 * s);
}

/* motor_params_set_models then motor_params_check: 0 ok, else the message */
API int t_set_models(const double *p, const char *field_model, const char *coil_model,
                     char *msg) {
    MotorParams m = params_of(p);
    return motor_params_set_models(&m, field_model, coil_model, msg) ||
           motor_params_check(&m, msg);
}
