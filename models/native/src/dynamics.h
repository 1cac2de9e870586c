/* The 6-DOF rigid mover over the stator: Newton-Euler with held DOFs, RK4, unilateral
 * contact with the touchdown located inside the step (mirrors src/maglev/dynamics.py). */
#ifndef DYNAMICS_H
#define DYNAMICS_H

#include "names.h"
#include "constants.h"   /* the values shared with src/maglev */

#include "wrench.h"

typedef struct {
    double m, g, inertia[3];   /* principal moments, mover frame [kg m^2] */
    int free[6];               /* per DOF x y z roll pitch yaw */
    double restitution;
} Body;

#define MAX_CORNERS 4

typedef struct {
    Body body;
    WrenchModel model;
    int n_sub, z_free, rotating, contact, touchdowns;
    double q[6], qd[6], v_impact;
    double i[N_COILS];         /* currents held over the step */
    cplx Gi[2][6];             /* G_m i, first harmonic, held attitude (Halbach: in model) */
    /* mass properties (Body.com and Body.foot in src/maglev; here set by mover_set_mass) */
    double com[3];             /* centre of mass, mover frame [m] (0: the origin) */
    double foot[2];            /* half-sizes of the bottom face [m] (0: contact at the origin) */
    double z_floor;            /* lowest footprint point below the origin, held attitude */
    /* mass properties / corner contact with rotations free (mass != 0) */
    int mass, touch, n_corners, nf, fidx[6];
    double corners[MAX_CORNERS][2];
    int nS, S[MAX_CORNERS];    /* resting corners */
    int nT, T[MAX_CORNERS];    /* of them, those carrying a contact force */
    double lam[MAX_CORNERS];   /* their normal forces [N] */
    int nC, C[MAX_CORNERS];    /* corners the touchdown search looks at */
    /* Coulomb friction (mover_set_friction; 0: frictionless): the planar DOFs P it acts on */
    double mu_s, mu_k;
    int friction, fmode, nP, P[3], nfa, fidx_all[6], nfh, fidx_held[6], has_fref;
    double fdir[MAX_CORNERS][2];  /* slip directions of the pass (translation: fdir[0]) */
    double fref[3];            /* the planar velocities at a sliding pass's start */
} Mover;

/* 0 ok, else non-zero with a message. q0: initial pose; velocities start at zero. */
int mover_init(Mover *mv, const MotorParams *p, const Body *body, const double q0[6],
               int n_sub, char *msg);
/* The mass-properties options on a mover just initialised (before its first step): centre of
 * mass and footprint half-sizes (zeros: the paper's model). 0 ok, else non-zero with a
 * message. */
int mover_set_mass(Mover *mv, const double com[3], const double foot[2], char *msg);
/* Coulomb friction at the contact(s): static and kinetic coefficients (0 <= mu_k <= mu_s; 0:
 * frictionless), on a mover just initialised. 0 ok, else non-zero with a message. */
int mover_set_friction(Mover *mv, double mu_static, double mu_kinetic, char *msg);
void mover_step(Mover *mv, const double currents[N_COILS], double h);
void mover_twist(const Mover *mv, double twist[6]);
/* normal force of the stator on the mover [N] (0 when airborne) */
double mover_contact_force(Mover *mv);
/* the mass-properties model's pieces (for the tests): M qdd = rhs with every DOF free */
void mass_terms(const Body *b, const double com[3], const double q[6], const double qd[6],
                const double wrench[6], double M[6][6], double rhs[6]);
double corner_gap(const double q[6], const double corner[2]);
void corner_row(const double q[6], const double qd[6], const double corner[2], double row[6],
                double *kappa);
/* w = A lam + b >= 0, lam >= 0, lam.w = 0 (n <= 4) by enumeration; the active set in T */
void lcp(int n, double A[MAX_CORNERS][MAX_CORNERS], const double b[MAX_CORNERS], double tol_lam,
         double tol_w, int T[MAX_CORNERS], int *nT, double lam[MAX_CORNERS],
         double w[MAX_CORNERS]);
double mechanical_energy(const Body *b, const double com[3], const double q[6],
                         const double qd[6]);
/* wrench (6) and back-EMF (12) at the current state and held currents */
void mover_coil_outputs(Mover *mv, double wrench[6], double emf[N_COILS]);

/* The right-hand side each RK4 stage of mover_step evaluates (Model Exchange, plant_me.c):
 * hold the currents, then dy/dt of y = (q, qd) (12) with z held unless zfree. 0, or 1 for
 * the mass-properties and friction models (their passes hold state: no plain right-hand
 * side). mover_lift: F_z [N] of the held currents at pose q. */
void mover_hold_currents(Mover *mv, const double currents[N_COILS]);
int mover_derivative(Mover *mv, const double y[12], int zfree, double dy[12]);
double mover_lift(Mover *mv, const double q[6]);

#endif
