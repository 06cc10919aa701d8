/*
 * simulate.c - the CVODE driver behind sim_run (see simulate.h).
 *
 * Flow: validate -> build SUNContext, vector, CVODE memory, nonlinear (and,
 * for BDF, linear) solver -> march sample by sample, stopping at each torque
 * breakpoint (CVodeSetStopTime, then CVodeReInit with the segment index
 * advanced) -> derive the output series from the stored states.  Every
 * SUNDIALS call is checked; every exit goes through `cleanup`.
 */
#include "simulate.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include "integrator.h"
#include "lagrange1.h"

const char *const sim_initial_names[SIM_INITIAL_COUNT] = {
    "x", "y", "psi", "v_xi", "v_eta", "omega",
};

double *sim_initial_ref(sim_initial *s, int i)
{
    switch (i) {
    case 0: return &s->x;
    case 1: return &s->y;
    case 2: return &s->psi;
    case 3: return &s->v_xi;
    case 4: return &s->v_eta;
    case 5: return &s->omega;
    default: return NULL;
    }
}

const char *sim_method_name(sim_method m)
{
    return m == SIM_BDF ? "bdf" : m == SIM_ERK ? "erk" : "adams";
}

static const struct {
    const char *name, *unit;
} series_info[SIM_SERIES_COUNT] = {
    {"t", "s"},      {"x", "m"},       {"y", "m"},       {"psi", "rad"},
    {"v_xi", "m/s"}, {"v_eta", "m/s"}, {"omega", "rad/s"}, {"w1", "rad/s"},
    {"w2", "rad/s"}, {"w3", "rad/s"},  {"w4", "rad/s"},  {"M1", "N m"},
    {"M2", "N m"},   {"M3", "N m"},    {"M4", "N m"},    {"kinetic_energy", "J"},
    {"work", "J"},   {"constraint_residual", "rad/s"},    {"F1", "N"},
    {"F2", "N"},     {"F3", "N"},      {"F4", "N"},
};

const char *sim_series_name(sim_series s)
{
    return (unsigned)s < SIM_SERIES_COUNT ? series_info[s].name : NULL;
}

const char *sim_series_unit(sim_series s)
{
    return (unsigned)s < SIM_SERIES_COUNT ? series_info[s].unit : NULL;
}

void sim_request_init(sim_request *r)
{
    memset(r, 0, sizeof *r);
    r->robot = robot_params_default();
    r->torques.kind = TORQUE_CONSTANT;
    r->samples = SIM_DEFAULT_SAMPLES;
    r->solver.rtol = SIM_DEFAULT_RTOL;
    r->solver.atol = SIM_DEFAULT_ATOL;
    r->solver.method = SIM_ADAMS;
    r->solver.max_steps = SIM_DEFAULT_MAX_STEPS;
}

void sim_request_free(sim_request *r)
{
    if (r)
        torque_profile_free(&r->torques);
}

const double *sim_result_series(const sim_result *r, sim_series s)
{
    if ((int)s < 0 || (int)s >= r->series_count || !r->data)
        return NULL;
    return r->data + (size_t)s * r->samples;
}

void sim_result_free(sim_result *r)
{
    if (!r)
        return;
    free(r->data);
    r->data = NULL;
}

static int series_count_of(dyn_model m)
{
    return m == DYN_EXACT ? SIM_SERIES_COUNT : SIM_SERIES_COMMON;
}

size_t sim_result_bytes(dyn_model m, size_t samples)
{
    return (size_t)series_count_of(m) * samples * sizeof(double);
}

static void set_error(sim_error *err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void set_error(sim_error *err, const char *fmt, ...)
{
    if (!err)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->message, sizeof err->message, fmt, ap);
    va_end(ap);
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* State shared with the RHS callback and the error handler. */
typedef struct solve_ctx {
    dyn_model model;
    robot_coeffs coeffs;
    const torque_profile *torques;
    size_t segment;
} solve_ctx;

static int rhs_callback(realtype t, N_Vector y, N_Vector ydot, void *user_data)
{
    solve_ctx *s = user_data;
    double M[4];
    torque_eval_on(s->torques, s->segment, t, M);
    dyn_rhs(s->model, &s->coeffs, M, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    return 0;
}

static int validate(const sim_request *req, sim_error *err)
{
    robot_coeffs c;
    if (robot_coeffs_compute(&req->robot, &c) != 0) {
        set_error(err, "robot parameters must be finite and positive");
        return -EINVAL;
    }
    if (torque_profile_validate(&req->torques, NULL) != 0) {
        set_error(err, "torque profile is invalid (non-finite value or knots not increasing)");
        return -EINVAL;
    }
    if (!isfinite(req->t_end) || !(req->t_end > 0.0)) {
        set_error(err, "t_end must be finite and positive");
        return -EINVAL;
    }
    if (req->samples < 2 || req->samples > SIZE_MAX / (SIM_SERIES_COUNT * sizeof(double))) {
        set_error(err, "samples must be at least 2");
        return -EINVAL;
    }
    const sim_solver *sv = &req->solver;
    if (!(sv->rtol > 0.0) || !(sv->atol > 0.0) || !isfinite(sv->rtol) || !isfinite(sv->atol) ||
        sv->max_steps <= 0) {
        set_error(err, "solver tolerances and max_steps must be positive");
        return -EINVAL;
    }
    sim_initial in = req->initial;
    for (int i = 0; i < SIM_INITIAL_COUNT; i++) {
        if (!isfinite(*sim_initial_ref(&in, i))) {
            set_error(err, "initial state must be finite");
            return -EINVAL;
        }
    }
    return 0;
}

static void initial_state(const sim_request *req, dyn_model m, const robot_coeffs *c,
                          double *y)
{
    const double v[3] = {req->initial.v_xi, req->initial.v_eta, req->initial.omega};
    double w[4];
    dyn_wheels_from_body(c, v, w);
    y[0] = req->initial.x;
    y[1] = req->initial.y;
    y[2] = req->initial.psi;
    for (int i = 0; i < dyn_wheel_count(m); i++)
        y[3 + i] = w[i];
    y[dyn_work_index(m)] = 0.0;
}

/* Largest step we allow: a fraction of the shortest sine period. */
static double max_step_of(const torque_profile *p)
{
    if (p->kind != TORQUE_SINE)
        return 0.0; /* no limit */
    double fmax = 0.0;
    for (int i = 0; i < 4; i++)
        if (p->amplitude[i] != 0.0)
            fmax = fmax > fabs(p->frequency[i]) ? fmax : fabs(p->frequency[i]);
    return fmax > 0.0 ? 0.05 / fmax : 0.0;
}

static void accumulate_stats(integrator *it, sim_stats *st)
{
    long steps, rhs, etf, nlf;
    integrator_counters(it, &steps, &rhs, &etf, &nlf);
    st->steps += steps;
    st->rhs_evals += rhs;
    st->error_test_fails += etf;
    st->nonlinear_fails += nlf;
}

/* Fills the output series from the sampled states ys (samples x n). */
static void derive_series(const sim_request *req, const solve_ctx *s, const double *ys, int n,
                          sim_result *out)
{
    const size_t N = out->samples;
    double *col[SIM_SERIES_COUNT];
    for (int k = 0; k < out->series_count; k++)
        col[k] = out->data + (size_t)k * N;
    for (size_t j = 0; j < N; j++) {
        const double *y = ys + j * (size_t)n;
        const double t = req->t_end * (double)j / (double)(N - 1);
        double w[4], v[3], M[4];
        dyn_wheel_speeds(s->model, y, w);
        dyn_body_velocity(s->model, &s->coeffs, w, v);
        torque_eval(s->torques, t, M);
        const double T = dyn_kinetic_energy(&s->coeffs, v, w);
        col[SIM_T][j] = t;
        col[SIM_X][j] = y[0];
        col[SIM_Y][j] = y[1];
        col[SIM_PSI][j] = y[2];
        col[SIM_V_XI][j] = v[0];
        col[SIM_V_ETA][j] = v[1];
        col[SIM_OMEGA][j] = v[2];
        for (int i = 0; i < 4; i++) {
            col[SIM_W1 + i][j] = w[i];
            col[SIM_M1 + i][j] = M[i];
        }
        col[SIM_KINETIC_ENERGY][j] = T;
        col[SIM_WORK][j] = y[dyn_work_index(s->model)];
        col[SIM_CONSTRAINT_RESIDUAL][j] = w[0] + w[1] - w[2] - w[3];
        if (s->model == DYN_EXACT) {
            const double cp = cos(y[2]), sp = sin(y[2]);
            const double qd[7] = {v[0] * cp - v[1] * sp, v[0] * sp + v[1] * cp, v[2],
                                  w[0], w[1], w[2], w[3]};
            double F[4] = {NAN, NAN, NAN, NAN};
            (void)lag1_exact_forces(&s->coeffs, y[2], qd, M, F);
            for (int i = 0; i < 4; i++)
                col[SIM_F1 + i][j] = F[i];
        }
    }
}

static int all_finite(const double *y, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(y[i]))
            return 0;
    return 1;
}

int sim_run(const sim_request *req, dyn_model model, sim_result *out, sim_error *err)
{
    memset(out, 0, sizeof *out);
    if (err)
        err->message[0] = '\0';
    if ((unsigned)model >= DYN_MODEL_COUNT) {
        set_error(err, "unknown model");
        return -EINVAL;
    }
    int rc = validate(req, err);
    if (rc != 0)
        return rc;

    const double t_start = now_seconds();
    const int n = dyn_state_size(model);
    const size_t N = req->samples;
    solve_ctx s = {.model = model, .torques = &req->torques};
    (void)robot_coeffs_compute(&req->robot, &s.coeffs);

    SUNContext sunctx = NULL;
    N_Vector y = NULL;
    integrator *it = NULL;
    double *ys = NULL;
    sim_stats st = {0};

    out->model = model;
    out->robot = req->robot;
    out->samples = N;
    out->series_count = series_count_of(model);
    ys = malloc(N * (size_t)n * sizeof *ys);
    out->data = malloc(sim_result_bytes(model, N));
    if (!ys || !out->data) {
        set_error(err, "out of memory for %zu samples", N);
        rc = -ENOMEM;
        goto cleanup;
    }

#define CHECK_SUN(call)                                                                        \
    do {                                                                                       \
        if ((call) < 0) {                                                                      \
            set_error(err, "solver call failed: %s", #call);                                   \
            rc = -EDOM;                                                                        \
            goto cleanup;                                                                      \
        }                                                                                      \
    } while (0)

    if (SUNContext_Create(NULL, &sunctx) != 0 || !sunctx) {
        set_error(err, "cannot create SUNDIALS context");
        rc = -ENOMEM;
        goto cleanup;
    }
    y = N_VNew_Serial(n, sunctx);
    if (!y) {
        set_error(err, "cannot allocate the state vector");
        rc = -ENOMEM;
        goto cleanup;
    }
    double *yv = N_VGetArrayPointer(y);
    initial_state(req, model, &s.coeffs, yv);
    memcpy(ys, yv, (size_t)n * sizeof *ys);

    double t = 0.0;
    s.segment = torque_segment_of(&req->torques, t);
    {
        char msg[200] = "";
        rc = integrator_create(req->solver.method, sunctx, y, t, rhs_callback, &s, req->solver.rtol,
                               req->solver.atol, max_step_of(&req->torques), &it, msg, sizeof msg);
        if (rc != 0) {
            set_error(err, "%s", msg);
            goto cleanup;
        }
    }

    /* Breakpoints closer than this to the current time are stepped over:
     * the state cannot change measurably there, and the steppers refuse a
     * tout that close to t0. */
    const double tiny = 64.0 * DBL_EPSILON * req->t_end;
    /* A re-initialisation keeps the old stop time (and SUNDIALS 6.4 cannot
     * clear it), so a stop time is always set: the segment's end or t_end. */
    double seg_end = torque_segment_end(&req->torques, s.segment);
    double stop = seg_end < req->t_end ? seg_end : req->t_end;
    CHECK_SUN(integrator_set_stop_time(it, stop));

    for (size_t j = 1; j < N; j++) {
        const double tout = j == N - 1 ? req->t_end : req->t_end * (double)j / (double)(N - 1);
        while (t < tout) {
            if (seg_end - t <= tiny) { /* at a breakpoint: restart past it */
                accumulate_stats(it, &st);
                t = seg_end;
                s.segment++;
                seg_end = torque_segment_end(&req->torques, s.segment);
                CHECK_SUN(integrator_reinit(it, t, y));
                stop = seg_end < req->t_end ? seg_end : req->t_end;
                CHECK_SUN(integrator_set_stop_time(it, stop));
                st.restarts++;
                continue;
            }
            double target = seg_end < tout ? seg_end : tout;
            if (target - t <= tiny) {
                t = target; /* sample time within round-off of t */
                break;
            }
            long done, unused;
            integrator_counters(it, &done, &unused, &unused, &unused);
            long left = req->solver.max_steps - (st.steps + done);
            if (left <= 0) {
                set_error(err, "step cap of %ld steps reached at t = %.6g s", req->solver.max_steps, t);
                rc = -E2BIG;
                goto cleanup;
            }
            CHECK_SUN(integrator_set_max_steps(it, left < SIM_CHUNK_STEPS ? left : SIM_CHUNK_STEPS));
            integrator_status status = integrator_advance(it, target, y, &t);
            if (status == INTEG_FAILED) {
                set_error(err, "solver failed at t = %.6g s: %s", t, integrator_message(it));
                rc = -EDOM;
                goto cleanup;
            }
            if (status == INTEG_STOPPED)
                t = stop; /* exactly, so the restart test above fires */
            if (!all_finite(yv, n)) {
                set_error(err, "the solution became non-finite at t = %.6g s", t);
                rc = -EDOM;
                goto cleanup;
            }
            if (req->solver.cancel && atomic_load(req->solver.cancel)) {
                set_error(err, "cancelled");
                rc = -ECANCELED;
                goto cleanup;
            }
            if (req->solver.max_wall_s > 0.0 && now_seconds() - t_start > req->solver.max_wall_s) {
                set_error(err, "wall-clock limit of %.3g s exceeded at t = %.6g s",
                          req->solver.max_wall_s, t);
                rc = -ETIMEDOUT;
                goto cleanup;
            }
        }
        memcpy(ys + j * (size_t)n, yv, (size_t)n * sizeof *ys);
    }
    accumulate_stats(it, &st);
    derive_series(req, &s, ys, n, out);
    st.wall_seconds = now_seconds() - t_start;
    out->stats = st;
    rc = 0;
#undef CHECK_SUN

cleanup:
    integrator_free(it);
    N_VDestroy(y);
    SUNContext_Free(&sunctx);
    free(ys);
    if (rc != 0)
        sim_result_free(out);
    return rc;
}
