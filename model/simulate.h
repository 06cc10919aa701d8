/*
 * simulate.h - one simulation of one model: request in, sampled trajectory out.
 *
 * The solve integrates the model's state (dynamics.h) with CVODE from t = 0
 * to t_end and samples it at `samples` evenly spaced times (both ends
 * included).  The integrator is stopped at every torque breakpoint (knot of a
 * piecewise profile) and re-initialised there, so no step straddles a jump in
 * M or dM/dt.  Adams-Moulton with fixed-point iteration is the default (the
 * system is non-stiff); BDF with Newton and a dense solver is selectable.
 *
 * Every model starts from the same physical state: the pose and body
 * velocities of `initial`, with wheel speeds from the exact no-slip
 * constraints (11).
 *
 * Work is bounded three ways: a total step cap, a wall-clock limit and an
 * optional cancel flag, all checked at least every SIM_CHUNK_STEPS steps.
 *
 * Ownership: a sim_request owns its torque profile (sim_request_free); a
 * sim_result owns its series buffer (sim_result_free).  Both free functions
 * accept NULL.  Thread safety: sim_run uses its own SUNContext and touches
 * no global state, so any number may run at once on different threads.
 */
#ifndef MECANUM_SIMULATE_H
#define MECANUM_SIMULATE_H

#include <stdatomic.h>
#include <stddef.h>

#include "dynamics.h"
#include "robot.h"
#include "torque.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SIM_CHUNK_STEPS 500
#define SIM_DEFAULT_SAMPLES 501
#define SIM_DEFAULT_RTOL 1e-8
#define SIM_DEFAULT_ATOL 1e-10
#define SIM_DEFAULT_MAX_STEPS 2000000L

typedef struct sim_initial {
    double x, y, psi, v_xi, v_eta, omega;
} sim_initial;

#define SIM_INITIAL_COUNT 6
extern const char *const sim_initial_names[SIM_INITIAL_COUNT];
double *sim_initial_ref(sim_initial *s, int i);

typedef enum sim_method { SIM_ADAMS = 0, SIM_BDF, SIM_ERK } sim_method;
const char *sim_method_name(sim_method m);

typedef struct sim_solver {
    double rtol, atol;
    sim_method method;
    long max_steps;         /* total over the whole run, > 0 */
    double max_wall_s;      /* wall-clock limit in seconds; <= 0: none */
    const atomic_int *cancel; /* if non-NULL and set, the run stops: -ECANCELED */
} sim_solver;

typedef struct sim_request {
    robot_params robot;
    torque_profile torques;
    sim_initial initial;
    double t_end;
    size_t samples;
    sim_solver solver;
} sim_request;

/* Defaults: robot (101), constant zero torques, zero state, t_end 0 (unset). */
void sim_request_init(sim_request *r);
void sim_request_free(sim_request *r);

/* Output series, in the order they are written. F1..F4 exist for exact only. */
typedef enum sim_series {
    SIM_T, SIM_X, SIM_Y, SIM_PSI, SIM_V_XI, SIM_V_ETA, SIM_OMEGA,
    SIM_W1, SIM_W2, SIM_W3, SIM_W4, SIM_M1, SIM_M2, SIM_M3, SIM_M4,
    SIM_KINETIC_ENERGY, SIM_WORK, SIM_CONSTRAINT_RESIDUAL,
    SIM_F1, SIM_F2, SIM_F3, SIM_F4,
    SIM_SERIES_COUNT
} sim_series;
#define SIM_SERIES_COMMON SIM_F1 /* series every model has */

const char *sim_series_name(sim_series s);
/* Unit of a series ("s", "m", "rad", "m/s", "rad/s", "N m", "J", "N"). */
const char *sim_series_unit(sim_series s);

typedef struct sim_stats {
    long steps, rhs_evals, error_test_fails, nonlinear_fails;
    long restarts; /* re-initialisations at torque breakpoints */
    double wall_seconds;
} sim_stats;

typedef struct sim_result {
    dyn_model model;
    robot_params robot;
    size_t samples;
    int series_count; /* SIM_SERIES_COMMON, or SIM_SERIES_COUNT for exact */
    double *data;     /* series_count blocks of `samples` doubles */
    sim_stats stats;
} sim_result;

/* Series s of a result (samples doubles), or NULL if the model lacks it. */
const double *sim_result_series(const sim_result *r, sim_series s);
void sim_result_free(sim_result *r);

/* Bytes a result of this model and sample count holds (for memory bounds). */
size_t sim_result_bytes(dyn_model m, size_t samples);

typedef struct sim_error {
    char message[256];
} sim_error;

/*
 * Runs `model` on *req and fills *out (zeroed first).  Returns 0 or:
 *   -EINVAL     invalid request (robot, torques, t_end, samples, solver)
 *   -ENOMEM     out of memory
 *   -E2BIG      the step cap was reached before t_end
 *   -ETIMEDOUT  the wall-clock limit was reached
 *   -ECANCELED  the cancel flag was set
 *   -EDOM       the solver failed (error test, convergence, non-finite state)
 * On failure *out holds nothing to free, and err->message (err may be NULL)
 * says why in a sentence.
 */
int sim_run(const sim_request *req, dyn_model model, sim_result *out, sim_error *err);

#ifdef __cplusplus
}
#endif
#endif
