/* Field, coil geometry and the wrench per ampere of every coil, Gamma(q) (6 x 12), with the
 * back-EMF from the same matrix (mirrors src/maglev/field.py, geometry.py and wrench.py).
 *
 * B(r) = Re sum_m b_m exp(w_m . r) with two plane waves; at a fixed attitude R,
 * Gamma(p, R) = Re sum_m exp(w_m . p) G_m(R), and G_m is a sum of closed-form box integrals
 * over the 48 conductor bars (exact at any pose). */
#ifndef WRENCH_H
#define WRENCH_H

#include "cplx.h"
#include "params.h"

#define N_COILS 12
#define N_BARS 48

typedef struct {
    double centre[N_BARS][3], half[N_BARS][3], direction[N_BARS][3];   /* mover frame */
    double scale;                                                      /* turns / (c h) */
    cplx w[2][3], b[2][3];                                             /* plane waves */
    double k;
} Geometry;

typedef struct {
    Geometry geo;
    int cached;                         /* G and Gr hold the basis of `attitude` */
    double attitude[3];
    cplx G[2][6][N_COILS];
    double Gr[4][6 * N_COILS];          /* Re G0, -Im G0, Re G1, -Im G1 */
} WrenchModel;

void rotation(double roll, double pitch, double yaw, double R[3][3]);
void geometry_init(Geometry *geo, const MotorParams *p);
void wrench_basis(const Geometry *geo, double R[3][3], cplx G[2][6][N_COILS]);

void wrench_model_init(WrenchModel *wm, const MotorParams *p);
/* G of the attitude (roll, pitch, yaw), recomputed only when it changed */
void wrench_model_basis(WrenchModel *wm, const double attitude[3]);
/* Gamma(q) [N/A, N.m/A] at pose q = (x, y, z, roll, pitch, yaw) */
void wrench_model_matrix(WrenchModel *wm, const double q[6], double gamma[6][N_COILS]);

#endif
