/* sweep_error.c - see sweep_error.h. */
#include "sweep_error.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include "../model/simulate.h"
#include "handler.h"

/* Every d-th sample: for a quantity at t_end, the last one only; else the
 * largest d <= SWEEP_ERROR_STRIDE that divides samples - 1. */
static size_t sample_stride(size_t samples, sweep_quantity q)
{
    if (q == SWEEP_Q_FINAL_R || q == SWEEP_Q_FINAL_W)
        return samples - 1;
    for (size_t d = SWEEP_ERROR_STRIDE; d >= 2; d--)
        if ((samples - 1) % d == 0)
            return d;
    return 1;
}

/* The largest gap, at the samples both share, between run a (every sample)
 * and run b (every d-th), in quantity q; *size gets q's size in a. */
static double run_gap(const sim_result *a, const sim_result *b, size_t d, sweep_quantity q, double *size)
{
    const size_t last = b->samples - 1;
    double gap = 0, big = 0;
    if (q == SWEEP_Q_FINAL_W) {
        for (int i = 0; i < 4; i++) {
            const double wa = sim_result_series(a, (sim_series)(SIM_W1 + i))[a->samples - 1];
            gap = fmax(gap, fabs(wa - sim_result_series(b, (sim_series)(SIM_W1 + i))[last]));
            big = fmax(big, fabs(wa));
        }
        *size = big;
        return gap;
    }
    const sim_series s0 = q == SWEEP_Q_PSI ? SIM_PSI : SIM_X;
    const double *ax = sim_result_series(a, s0), *bx = sim_result_series(b, s0);
    const double *ay = sim_result_series(a, SIM_Y), *by = sim_result_series(b, SIM_Y);
    for (size_t k = q == SWEEP_Q_FINAL_R ? last : 0; k <= last; k++) {
        const size_t j = k * d;
        if (q == SWEEP_Q_PSI) {
            gap = fmax(gap, fabs(ax[j] - bx[k]));
            big = fmax(big, fabs(ax[j]));
        } else {
            gap = fmax(gap, hypot(ax[j] - bx[k], ay[j] - by[k]));
            big = fmax(big, hypot(ax[j], ay[j]));
        }
    }
    *size = big;
    return gap;
}

size_t sweep_cell_errors_bytes(const api_request *req, sweep_quantity q)
{
    sim_request loose = req->sim; /* read only: a shallow copy is enough */
    loose.samples = (req->sim.samples - 1) / sample_stride(req->sim.samples, q) + 1;
    size_t most = 0;
    for (int i = 0; i < req->model_count; i++) {
        const size_t states = loose.samples * (size_t)sim_state_size(&loose, req->models[i]) * sizeof(double);
        const size_t bytes = sim_request_result_bytes(&loose, req->models[i]) + states;
        most = bytes > most ? bytes : most;
    }
    return most;
}

int sweep_cell_errors(api_request *req, const sim_result *runs, sweep_quantity q, double *out, api_error *err)
{
    const size_t d = sample_stride(req->sim.samples, q);
    double run_err[DYN_MODEL_COUNT];
    req->sim.samples = (req->sim.samples - 1) / d + 1;
    for (int i = 0; i < req->model_count; i++) {
        sim_result loose;
        memset(&loose, 0, sizeof loose);
        req->sim.solver.method = runs[i].stats.method;
        req->sim.solver.rtol = fmin(1e-2, runs[i].stats.rtol * SWEEP_ERROR_LOOSEN);
        req->sim.solver.atol = fmin(1.0, runs[i].stats.atol * SWEEP_ERROR_LOOSEN);
        int rc = api_run_model(req, i, &loose, err);
        if (rc == 0) {
            double size;
            run_err[i] = run_gap(&runs[i], &loose, d, q, &size);
            run_err[i] += SWEEP_ERROR_ROUNDING * DBL_EPSILON * size;
        }
        sim_result_free(&loose);
        if (rc != 0)
            return rc;
    }
    for (int i = 1; i < req->model_count; i++)
        out[i - 1] = (run_err[0] + run_err[i]) / SWEEP_ERROR_MARGIN;
    return 0;
}
