/*
 * integrator.h - one interface over the SUNDIALS time steppers the driver
 * can use, so simulate.c has a single marching loop:
 *   SIM_ADAMS  CVODE, Adams-Moulton (orders 1-12), fixed-point iteration
 *   SIM_BDF    CVODE, BDF (orders 1-5), Newton with a dense linear solver
 *   SIM_ERK       ARKODE ERKStep, Verner's 6(5) explicit pair (8 stages)
 *   SIM_VERNER87  ARKODE ERKStep, Verner's 8(7) explicit pair (13 stages)
 * Both explicit tables get the FSAL stage that SUNDIALS 6.4 needs
 * (erk_tables.h).  ARKODE's dense output is Hermite of degree <= 5, good to
 * ~1e-5 m here, so the driver stops explicit methods at every sample
 * (integrator_is_explicit); CVODE's Nordsieck interpolant has the method's
 * own order and is used as is.  SIM_AUTO must be resolved before create.
 * Every SUNDIALS call is checked; the stepper's own error text is kept for
 * the caller (integrator_message).
 *
 * Events (integrator_watch_first_fall): SUNDIALS' rootfinder checks the
 * signs of the watched functions at every step's end, so a crossing inside
 * a step is found whatever the output times.  It then locates the crossing
 * on the dense output: CVODE's interpolant has the method's order, so its
 * time is used as is; ARKODE's Hermite output does not (see above), so for
 * the explicit methods the last step is re-integrated from its start by a
 * second stepper of the same method and tolerances, and the crossing found
 * by the Illinois method on those re-integrated states (refine_fall).
 * Measured on test_motors' ramp (rtol 1e-10, verner87): Hermite degree 5
 * was 2.7e-9 s off (and costs 4 RHS per later sample), the replay 3e-15 s,
 * for about 40 replayed steps once.
 * The re-integration takes its own adaptive steps from the step's start,
 * so it is a second solution that agrees with the run's to the run's
 * tolerance, not the run's own steps; the crossing is located on it to the
 * rootfinder's time tolerance 100 u (|t| + |h|).  Its steps and RHS
 * evaluations are added to the run's statistics (and count against the
 * step cap).
 *
 * Ownership: integrator_create allocates the stepper memory, solvers and
 * matrix; integrator_free releases them (accepts NULL).  The caller owns the
 * SUNContext and the state vector, and must keep both alive until then.
 */
#ifndef MECANUM_INTEGRATOR_H
#define MECANUM_INTEGRATOR_H

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include "sim_method.h"

typedef struct integrator integrator;
typedef int (*integrator_rhs)(realtype t, N_Vector y, N_Vector ydot, void *user);
/* g[0..n-1] at (t, y); the `user` of integrator_create; 0, or nonzero to fail. */
typedef int (*integrator_events)(realtype t, N_Vector y, realtype *g, void *user);
#define INTEGRATOR_MAX_EVENTS 8

typedef enum integrator_status {
    INTEG_REACHED = 0, /* at tout */
    INTEG_STOPPED,     /* at the stop time */
    INTEG_CHUNK,       /* the step budget of this call ran out: call again */
    INTEG_EVENT,       /* a watched function fell to <= 0 at *t (watch ended) */
    INTEG_FAILED       /* see integrator_message */
} integrator_status;

/* 1 for the ARKODE explicit methods, which must stop at each sample. */
int integrator_is_explicit(sim_method method);

/* Returns 0, -ENOMEM, or -EDOM (a setup call failed; message says which). */
int integrator_create(sim_method method, SUNContext ctx, N_Vector y0, double t0,
                      integrator_rhs rhs, void *user, double rtol, double atol, double hmax,
                      integrator **out, char *message, size_t message_size);
/* Restart at (t0, y0), keeping tolerances and settings. 0 or -EDOM. */
int integrator_reinit(integrator *it, double t0, N_Vector y0);
/* The caller stops at every output time (explicit methods): use the
 * cheapest dense output.  Before the first advance; 0 or -EDOM. */
int integrator_stopping_at_samples(integrator *it);
int integrator_set_stop_time(integrator *it, double tstop);
int integrator_set_max_steps(integrator *it, long steps);
/*
 * Watches n (1..INTEGRATOR_MAX_EVENTS) functions g_i(t, y), positive now:
 * at the first time one of them falls to zero or below, integrator_advance
 * returns INTEG_EVENT with *t that time and y the state there, and watching
 * ends (the stepper itself carries on from where it was).  Watching
 * survives integrator_reinit, but a jump at a restart is not a crossing the
 * rootfinder sees: the caller checks g there.  0, -ENOMEM or -EDOM.
 */
int integrator_watch_first_fall(integrator *it, int n, integrator_events g);
/* Ends watching (nothing if not watching); 0 or -EDOM. */
int integrator_end_watch(integrator *it);
/* Advances towards tout (normal mode); *t is where it stopped. */
integrator_status integrator_advance(integrator *it, double tout, N_Vector y, double *t);
/* Counters since the last (re)initialisation, with the re-integrations
 * that located an event. */
void integrator_counters(integrator *it, long *steps, long *rhs_evals, long *error_test_fails,
                         long *nonlinear_fails);
const char *integrator_message(const integrator *it);
void integrator_free(integrator *it);

#endif
