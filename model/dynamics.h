/*
 * dynamics.h - right-hand sides of the three models of the paper.
 *
 * Coordinates: centre of mass (x, y), heading psi, wheel angles phi_i; the
 * wheel speeds w_i = dphi_i/dt are numbered as in the paper's (10).  Body
 * velocities (v_xi, v_eta, omega) are the projections of the velocity of C on
 * the body axes and dpsi/dt, eq. (13).  All models integrate the state
 *
 *   y = (x, y, psi, w_1 .. w_nw, W)        nw = 3 (exact) or 4 (approximate*)
 *
 * where W = integral of sum_i M_i w_i dt is the work of the wheel torques,
 * carried along so that the energy balance T(t) - T(0) = W(t) can be checked.
 *
 * exact (Chaplygin, 3 dof):  w1, w2, w3 by (65) with k2, A2, C2 of (66);
 *     w4 = w1 + w2 - w3, and body velocities from the exact constraints (12):
 *     v_xi = R/2 (w1 + w2),  v_eta = R/2 (w3 - w1),  omega = R/(2a) (w2 - w3)
 * approximate (pseudoinverse + Lagrange II, 4 dof):  w' by (42) with (43);
 *     body velocities from the pseudoinverse constraints (36):
 *     v_xi = R/4 (w1+w2+w3+w4), v_eta = R/4 (-w1+w2+w3-w4),
 *     omega = R/(4a) (-w1+w2-w3+w4)
 * approximate_nonholonomic (pseudoinverse + Chaplygin, 4 dof):  w' by (56)
 *     with k1 of (57); body velocities from (36) as above.
 * In every model x' = v_xi cos psi - v_eta sin psi, y' = v_xi sin psi +
 * v_eta cos psi (14), psi' = omega.  Here a = rho + l.
 *
 * (65) and (56) are checked against Lagrange's equations of the first kind in
 * tests/test_lagrange1.c; (42) against Lagrange II built from T* numerically.
 */
#ifndef MECANUM_DYNAMICS_H
#define MECANUM_DYNAMICS_H

#include <stddef.h>

#include "robot.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum dyn_model {
    DYN_EXACT = 0,
    DYN_APPROXIMATE,
    DYN_APPROXIMATE_NONHOLONOMIC,
    DYN_MODEL_COUNT
} dyn_model;

#define DYN_MAX_STATE 8

/* Request name ("exact", ...); NULL for an invalid model. */
const char *dyn_model_name(dyn_model m);
/* One-line description and the paper's equation numbers, for listings. */
const char *dyn_model_description(dyn_model m);
const char *dyn_model_equations(dyn_model m);
/* Returns 0 and sets *m, or -EINVAL for an unknown name. */
int dyn_model_parse(const char *name, dyn_model *m);

/* Number of independent wheel speeds in the state: 3 or 4. */
int dyn_wheel_count(dyn_model m);
/* Length of the state vector: 3 + wheel count + 1 (the work integral). */
int dyn_state_size(dyn_model m);
/* Index of the work integral W in the state. */
int dyn_work_index(dyn_model m);

/* All four wheel speeds from the state (w4 from the constraint for exact). */
void dyn_wheel_speeds(dyn_model m, const double *y, double w[4]);

/* Body velocities (v_xi, v_eta, omega) from four wheel speeds. */
void dyn_body_velocity(dyn_model m, const robot_coeffs *c, const double w[4], double v[3]);

/*
 * Wheel speeds that roll without slip for body velocities v (exact
 * constraints (11)): the common initial state of every model.
 */
void dyn_wheels_from_body(const robot_coeffs *c, const double v[3], double w[4]);

/* Kinetic energy T of (29) for body velocities v and wheel speeds w. */
double dyn_kinetic_energy(const robot_coeffs *c, const double v[3], const double w[4]);

/* ydot = f(y, M): the model's right-hand side (see header). */
void dyn_rhs(dyn_model m, const robot_coeffs *c, const double M[4], const double *y,
             double *ydot);

#ifdef __cplusplus
}
#endif
#endif
