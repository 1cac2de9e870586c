/* The 6-DOF rigid mover over the stator: Newton-Euler with held DOFs, RK4, unilateral
 * contact with the touchdown located inside the step (mirrors src/maglev/dynamics.py). */
#ifndef DYNAMICS_H
#define DYNAMICS_H

#include "wrench.h"

#define REST_SPEED 1e-6   /* [m/s] a bounce slower than this comes to rest */

typedef struct {
    double m, g, inertia[3];   /* principal moments, mover frame [kg m^2] */
    int free[6];               /* per DOF x y z roll pitch yaw */
    double restitution;
} Body;

typedef struct {
    Body body;
    WrenchModel model;
    int n_sub, z_free, rotating, contact, touchdowns;
    double q[6], qd[6], v_impact;
    double i[N_COILS];         /* currents held over the step */
    cplx Gi[2][6];             /* G_m i at the held attitude (translation-only path) */
} Mover;

/* 0 ok, else non-zero with a message. q0: initial pose; velocities start at zero. */
int mover_init(Mover *mv, const MotorParams *p, const Body *body, const double q0[6],
               int n_sub, char *msg);
void mover_step(Mover *mv, const double currents[N_COILS], double h);
void mover_twist(const Mover *mv, double twist[6]);
/* wrench (6) and back-EMF (12) at the current state and held currents */
void mover_coil_outputs(Mover *mv, double wrench[6], double emf[N_COILS]);

#endif
