/*
 * integrator.h - one interface over the SUNDIALS time steppers the driver
 * can use, so simulate.c has a single marching loop:
 *   SIM_ADAMS  CVODE, Adams-Moulton (orders 1-12), fixed-point iteration
 *   SIM_BDF    CVODE, BDF (orders 1-5), Newton with a dense linear solver
 *   SIM_ERK    ARKODE ERKStep, Verner's 6(5) explicit Runge-Kutta pair (8 stages)
 * Every SUNDIALS call is checked; the stepper's own error text is kept for
 * the caller (integrator_message).
 *
 * Ownership: integrator_create allocates the stepper memory, solvers and
 * matrix; integrator_free releases them (accepts NULL).  The caller owns the
 * SUNContext and the state vector, and must keep both alive until then.
 */
#ifndef MECANUM_INTEGRATOR_H
#define MECANUM_INTEGRATOR_H

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include "simulate.h"

typedef struct integrator integrator;
typedef int (*integrator_rhs)(realtype t, N_Vector y, N_Vector ydot, void *user);

typedef enum integrator_status {
    INTEG_REACHED = 0, /* at tout */
    INTEG_STOPPED,     /* at the stop time */
    INTEG_CHUNK,       /* the step budget of this call ran out: call again */
    INTEG_FAILED       /* see integrator_message */
} integrator_status;

/* Returns 0, -ENOMEM, or -EDOM (a setup call failed; message says which). */
int integrator_create(sim_method method, SUNContext ctx, N_Vector y0, double t0,
                      integrator_rhs rhs, void *user, double rtol, double atol, double hmax,
                      integrator **out, char *message, size_t message_size);
/* Restart at (t0, y0), keeping tolerances and settings. 0 or -EDOM. */
int integrator_reinit(integrator *it, double t0, N_Vector y0);
int integrator_set_stop_time(integrator *it, double tstop);
int integrator_set_max_steps(integrator *it, long steps);
/* Advances towards tout (normal mode); *t is where it stopped. */
integrator_status integrator_advance(integrator *it, double tout, N_Vector y, double *t);
/* Counters since the last (re)initialisation. */
void integrator_counters(integrator *it, long *steps, long *rhs_evals, long *error_test_fails,
                         long *nonlinear_fails);
const char *integrator_message(const integrator *it);
void integrator_free(integrator *it);

#endif
