/* Field, coil geometry and the wrench per ampere of every coil, Gamma(q) (6 x 12), with the
 * back-EMF from the same matrix (mirrors src/maglev/field.py, geometry.py and wrench.py).
 *
 * B(r) = Re sum_m b_m exp(w_m . r) with plane waves (2 for the first harmonic, the fitted
 * modes of halbach_modes.h for FIELD_HALBACH); at a fixed attitude R,
 * Gamma(p, R) = Re sum_m exp(w_m . p) G_m(R), and G_m is a sum of closed-form box integrals
 * over the 48 conductor bars (exact at any pose), or for COIL_TURNS over the segments of
 * nested turns (Gauss-Legendre across the bundle, exact along and through each segment). */
#ifndef WRENCH_H
#define WRENCH_H

#include "names.h"
#include "constants.h"   /* the values shared with src/maglev */

#include "cplx.h"
#include "halbach_modes.h"
#include "params.h"

#define N_COILS 12
#define N_BARS 48
#define MAX_SEGS (N_COILS * 4 * TURN_NODES)
#define MAX_WAVES (4 * HALBACH_N_MODES)         /* a mode is at most 4 plane waves */
#define MAX_HARM (HALBACH_ORDER + 1)            /* |a|, |b| of a wave (i a k, i b k, -k_ab) */
#define MOMENTS 10      /* degree of Gamma's z series: (1/8)^11 / 11! <= 2^-56 */

typedef struct {
    int n_seg, per_coil;                /* bars (4 per coil) or turn segments */
    int turns;                          /* 1: segments of nested turns (radial, weight) */
    double centre[MAX_SEGS][3], half[MAX_SEGS][3], direction[MAX_SEGS][3];   /* mover frame */
    int radial[MAX_SEGS];               /* turns: the axis across the bundle (0 x, 1 y) */
    double weight[MAX_SEGS];            /* turns: its Gauss-Legendre weight [m] */
    double scale;                       /* turns / (c h) */
    int n_waves;
    cplx w[MAX_WAVES][3], b[MAX_WAVES][3];   /* plane waves */
    double k;
    /* Halbach: wave m is (i a k, i b k, -kappa) with a = ia[m], b = ib[m]; its decay rate
     * kappa[group[m]], the groups (equal kappa, bit for bit) in order of first appearance */
    int ia[MAX_WAVES], ib[MAX_WAVES], group[MAX_WAVES], n_groups, n_harm;
    double kappa[MAX_WAVES + 1], kappa_max;
    double w_max, s_max;                /* max |w_m|, max |s| over the conductor boxes */
} Geometry;

/* the tilting basis (wrench.c, wrench.py): TPS in the free angles' deviations */
#define TILT_MONO ((TILT_DEGREE + 1) * (TILT_DEGREE + 2) * (TILT_DEGREE + 3) / 6)
#define TILT_UMONO ((TILT_DEGREE + 2) * (TILT_DEGREE + 3) * (TILT_DEGREE + 4) / 6)
#define TILT_TRIPLES ((TILT_DEGREE + 1) * (TILT_DEGREE + 2) * (TILT_DEGREE + 3) \
                      * (TILT_DEGREE + 4) * (TILT_DEGREE + 5) * (TILT_DEGREE + 6) / 720)

#define TILT_SUMS (N_COILS * 2 * 4)     /* per coil and i < 2: V_i, T_i0, T_i1, T_i2 */

typedef struct {                        /* monomials of degree <= n, graded */
    int n, exps[TILT_UMONO][3], deg[TILT_UMONO], upto[TILT_DEGREE + 2];
    int parent[TILT_UMONO], var[TILT_UMONO], plus[TILT_UMONO][3];
    int n_triples, triples[TILT_TRIPLES][3];    /* products: e_a + e_b = e_g */
} Tps;

typedef struct {                        /* one wave's work while a reference is built */
    Tps tu;                             /* the monomials in du = u - u0, degree <= D + 1 */
    double Rt[3][3][TILT_MONO];         /* R - R0 */
    cplx u[3][TILT_MONO], du[3][TILT_MONO], P[TILT_MONO][TILT_MONO];
    cplx M[TILT_UMONO][N_COILS][2];     /* the coils' moments in du */
    double MMr[TILT_MONO][TILT_SUMS], MMi[TILT_MONO][TILT_SUMS];   /* M_b, (b_j + 1) M_{b+e_j} */
    cplx S01[N_COILS][2][TILT_DEGREE + 2][TILT_DEGREE + 2];   /* sum d_i t_0 t_1 */
    cplx t[3][TILT_DEGREE + 2];         /* a segment's axis moments, and their box */
    double t_ch[3][2];
    cplx V[N_COILS][2][TILT_MONO], T[N_COILS][2][3][TILT_MONO];
    cplx G[6 * N_COILS][TILT_MONO];     /* the wave's mover-frame Gamma */
} TiltScratch;

typedef struct {
    Geometry geo;
    int cached;                         /* G (and Gr) hold the basis of `attitude` */
    double attitude[3], R[3][3];        /* and of its rotation R */
    cplx G[MAX_WAVES][6][N_COILS];
    double Gr[4][6 * N_COILS];          /* 2 waves: Re G0, -Im G0, Re G1, -Im G1 */
    /* Halbach, the fast paths (docs/physics.md, "Evaluating the wrench fast") */
    int xy_held;                        /* set by the owner: x, y stay where they are */
    int plane;                          /* A holds the plane (x, y) = plane_xy of G */
    double plane_xy[2];
    double A[MAX_WAVES][6 * N_COILS];   /* group g: Re sum_{m in g} e^{i (a k x + b k y)} G_m */
    int has_z;                          /* ez_ref[g] = exp(-kappa_g z_ref) */
    double z_ref, ez_ref[MAX_WAVES];
    int has_moments;                    /* B: the plane's z moments at z_ref */
    double B[MOMENTS + 1][6 * N_COILS]; /* sum_g e^{-kappa_g z_ref} (-kappa_g)^n A_g */
    double D[MOMENTS + 1][6 * N_COILS]; /* held currents, x, y held: B_n i (first 6) */
    double i[N_COILS];                  /* the held currents */
    cplx Gi[MAX_WAVES][6];              /* held currents, x, y free: (G_m i)[k] */
    /* rotations free, x, y held: the tilting basis around the reference tilt_att */
    int tilt_free[3];                   /* set by the owner: roll, pitch, yaw free */
    int tilt, tilt_ref_free[3];         /* A_tilt holds the reference (of those flags) */
    double tilt_att[3], tilt_xy[2];
    int tilt_has_z;                     /* B_tilt: A_tilt's z moments at tilt_z */
    double tilt_z, tilt_c[TILT_DEGREE + 1];   /* tilt_c: the majorant's reach per degree */
    double tilt_C[TILT_DEGREE + 1];     /* Halbach: weighted over the groups at tilt_z */
    double tilt_amp[TILT_GROUPS], tilt_L[TILT_GROUPS], tilt_cg[TILT_GROUPS][TILT_TERMS];
    int tilt_degree, tilt_builds;       /* the last evaluation's degree, references built */
    int tilt_Di_builds, tilt_Di_n;      /* first harmonic: A_tilt i (its first monomials) */
    double tilt_Di_i[N_COILS], tilt_Di[TILT_MONO][6];
    Tps tilt_tp;                        /* the reference's monomials (degree TILT_DEGREE) */
    double A_tilt[TILT_GROUPS][TILT_MONO][6 * N_COILS];   /* per decay group */
    double B_tilt[MOMENTS + 1][TILT_MONO][6 * N_COILS];
    TiltScratch tilt_scratch;
} WrenchModel;

void rotation(double roll, double pitch, double yaw, double R[3][3]);
/* bars or turns, first harmonic or Halbach modes: p's coil_model and field_model */
void geometry_init(Geometry *geo, const MotorParams *p);
/* G[m] for m < geo->n_waves */
void wrench_basis(const Geometry *geo, double R[3][3], cplx G[][6][N_COILS]);
/* exp(w_m . p) for every plane wave */
void wrench_phases(const Geometry *geo, const double p[3], cplx *e);
/* out[k] = Re sum_m exp(w_m . p) Gi[m][k], k < n: the held-attitude wrench of currents i
 * with Gi[6 m + k] = (G i)[m][k] (the plant's translation-only path; one exp per wave) */
void wrench_held(const Geometry *geo, const cplx *Gi, const double p[3], int n,
                 double *out);

void wrench_model_init(WrenchModel *wm, const MotorParams *p);
/* Halbach modes, attitude held: the currents i from q on (until the next call); then
 * wrench_model_held is the wrench (its first n entries) at a position p = (x, y, z): with
 * wm->xy_held, p's x, y must be q's (a sum over the decay rates), else anywhere */
void wrench_model_currents(WrenchModel *wm, const double q[6], const double i[N_COILS]);
void wrench_model_held(const WrenchModel *wm, const double p[3], int n, double *out);
/* G of the attitude (roll, pitch, yaw), recomputed only when it changed by more than
 * the rotation that leaves it within 2^-46 of its closed form (then kept) */
void wrench_model_basis(WrenchModel *wm, const double attitude[3]);
/* the first harmonic's tilting basis in use (x, y held, an angle free): then
 * wrench_model_tilt_wrench(q, i) = Gamma(q) i, contracted with i once per reference */
int wrench_model_tilt_held(const WrenchModel *wm);
void wrench_model_tilt_wrench(WrenchModel *wm, const double q[6], const double i[N_COILS],
                              double out[6]);
/* Gamma(q) [N/A, N.m/A] at pose q = (x, y, z, roll, pitch, yaw); with x, y held and a
 * tilt_free angle, from the tilting basis (its reference built or moved as needed) */
void wrench_model_matrix(WrenchModel *wm, const double q[6], double gamma[6][N_COILS]);

#endif
