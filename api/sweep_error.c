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

/* Series s of run r at sample j. */
static double at(const sim_result *r, sim_series s, size_t j)
{
    return sim_result_series(r, s)[j];
}

/* The gap vector between a and b in quantity q at samples ja, jb (g[0..3];
 * returns its length: 1 for psi, 2 for r, 4 for the wheels); *size gets
 * the larger of the two quantities' sizes there. */
static int gap_at(const sim_result *a, size_t ja, const sim_result *b, size_t jb, sweep_quantity q, double *g,
                  double *size)
{
    static const sim_series r[] = {SIM_X, SIM_Y}, psi[] = {SIM_PSI}, w[] = {SIM_W1, SIM_W2, SIM_W3, SIM_W4};
    const sim_series *s = q == SWEEP_Q_PSI ? psi : q == SWEEP_Q_FINAL_W ? w : r;
    const int n = q == SWEEP_Q_PSI ? 1 : q == SWEEP_Q_FINAL_W ? 4 : 2;
    double sa = 0, sb = 0;
    for (int i = 0; i < n; i++) {
        const double va = at(a, s[i], ja), vb = at(b, s[i], jb);
        g[i] = va - vb;
        sa = q == SWEEP_Q_FINAL_W ? fmax(sa, fabs(va)) : hypot(sa, va);
        sb = q == SWEEP_Q_FINAL_W ? fmax(sb, fabs(vb)) : hypot(sb, vb);
    }
    *size = fmax(sa, sb);
    return n;
}

/* The metric's norm of a gap vector: the largest wheel's, else Euclidean. */
static double gap_norm(const double *g, int n, sweep_quantity q)
{
    double v = 0;
    for (int i = 0; i < n; i++)
        v = q == SWEEP_Q_FINAL_W ? fmax(v, fabs(g[i])) : hypot(v, g[i]);
    return v;
}

/*
 * How far the metric moves from runs (a, b) on every d-th sample to runs
 * (ta, tb) on every sample: the larger of | max |g| - max |g'| | over the
 * metric's samples (g, g' the gap vectors) and, at each sample, the part of
 * the move d = g - g' that a norm near zero hides, |d|^2 / (|g| + |g'| + |d|)
 * (|d| where both gaps are noise, second order where they are resolved:
 * two noise gaps of equal size would otherwise show no move).  *size gets
 * q's largest size in (a, b).
 */
static double metric_move(const sim_result *a, const sim_result *b, size_t d, const sim_result *ta,
                          const sim_result *tb, sweep_quantity q, double *size)
{
    const size_t last = ta->samples - 1;
    double big = 0, m1 = 0, m2 = 0, hidden = 0;
    for (size_t k = q == SWEEP_Q_FINAL_R || q == SWEEP_Q_FINAL_W ? last : 0; k <= last; k++) {
        double g1[4], g2[4], dg[4], s, unused;
        const int n = gap_at(a, k * d, b, k * d, q, g1, &s);
        gap_at(ta, k, tb, k, q, g2, &unused);
        for (int i = 0; i < n; i++)
            dg[i] = g1[i] - g2[i];
        const double n1 = gap_norm(g1, n, q), n2 = gap_norm(g2, n, q), nd = gap_norm(dg, n, q);
        m1 = fmax(m1, n1), m2 = fmax(m2, n2);
        hidden = fmax(hidden, nd > 0 ? nd * nd / (n1 + n2 + nd) : 0);
        big = fmax(big, s);
    }
    *size = big;
    return fmax(fabs(m1 - m2), hidden);
}

/* The largest gap, at the samples both share, between run a (every sample)
 * and run b (every d-th), in quantity q; *size gets q's size. */
static double run_gap(const sim_result *a, const sim_result *b, size_t d, sweep_quantity q, double *size)
{
    const size_t last = b->samples - 1;
    double gap = 0, big = 0, s;
    for (size_t k = q == SWEEP_Q_FINAL_R || q == SWEEP_Q_FINAL_W ? last : 0; k <= last; k++) {
        double g[4];
        const int n = gap_at(a, k * d, b, k, q, g, &s);
        gap = fmax(gap, gap_norm(g, n, q));
        big = fmax(big, s);
    }
    *size = big;
    return gap;
}

size_t sweep_cell_errors_bytes(const api_request *req, sweep_quantity q)
{
    sim_request second = req->sim; /* read only: a shallow copy is enough */
    (void)q; /* the tight stage reads every d-th sample, whatever the quantity */
    second.samples = (req->sim.samples - 1) / sample_stride(req->sim.samples, SWEEP_Q_MAX_R) + 1;
    size_t all = 0;
    for (int i = 0; i < req->model_count; i++) /* the tight solves are held together */
        all += sim_request_result_bytes(&second, req->models[i]) +
               second.samples * (size_t)sim_state_size(&second, req->models[i]) * sizeof(double);
    return all;
}

/* Solves model i again with its run's method at `factor` times its
 * tolerances (rtol at most 1e-2 and at least 1e-14, atol within 1e-16..1). */
static int solve_again(api_request *req, int i, const sim_result *run, double factor, sim_result *out, api_error *err)
{
    memset(out, 0, sizeof *out);
    req->sim.solver.method = run->stats.method;
    req->sim.solver.rtol = fmax(1e-14, fmin(1e-2, run->stats.rtol * factor));
    req->sim.solver.atol = fmax(1e-16, fmin(1.0, run->stats.atol * factor));
    return api_run_model(req, i, out, err);
}

/* The loose bar of each non-reference model (out[i - 1]): the runs' own
 * differences to solves at SWEEP_ERROR_LOOSEN x their tolerances, summed
 * (a bound: | |a - b| - |a' - b'| | <= |a - a'| + |b - b'|). */
static int loose_bars(api_request *req, const sim_result *runs, size_t d, sweep_quantity q, double *out, api_error *err)
{
    double run_err[DYN_MODEL_COUNT];
    for (int i = 0; i < req->model_count; i++) {
        sim_result loose;
        int rc = solve_again(req, i, &runs[i], SWEEP_ERROR_LOOSEN, &loose, err);
        if (rc == 0) {
            double size;
            run_err[i] = run_gap(&runs[i], &loose, d, q, &size) + SWEEP_ERROR_LOOSE_ROUNDING * DBL_EPSILON * size;
        }
        sim_result_free(&loose);
        if (rc != 0)
            return rc;
    }
    for (int i = 1; i < req->model_count; i++)
        out[i - 1] = run_err[0] + run_err[i];
    return 0;
}

/* The tight bar of each non-reference model: how far the cell's metric
 * moves when every run is solved at 1 / SWEEP_ERROR_TIGHTEN of its
 * tolerances, plus the rounding floor (of at least 1 m, rad or rad/s: a
 * heading near zero still carries the rounding of the rest of the state). */
static int tight_bars(api_request *req, const sim_result *runs, size_t d, sweep_quantity q, double *out, api_error *err)
{
    sim_result tight[DYN_MODEL_COUNT];
    memset(tight, 0, sizeof tight);
    int rc = 0;
    for (int i = 0; rc == 0 && i < req->model_count; i++)
        rc = solve_again(req, i, &runs[i], 1.0 / SWEEP_ERROR_TIGHTEN, &tight[i], err);
    for (int i = 1; rc == 0 && i < req->model_count; i++) {
        double size;
        const double move = metric_move(&runs[0], &runs[i], d, &tight[0], &tight[i], q, &size);
        out[i - 1] = move + SWEEP_ERROR_ROUNDING * DBL_EPSILON * fmax(size, 1.0);
    }
    for (int i = 0; i < req->model_count; i++)
        sim_result_free(&tight[i]);
    return rc;
}

int sweep_cell_errors(api_request *req, const sim_result *runs, sweep_quantity q, const double *values, double *out,
                      api_error *err)
{
    const size_t samples = req->sim.samples, d = sample_stride(samples, q);
    req->sim.samples = (samples - 1) / d + 1;
    int rc = loose_bars(req, runs, d, q, out, err);
    int decides = 0;
    for (int i = 1; rc == 0 && i < req->model_count; i++)
        decides |= values[i - 1] <= SWEEP_ERROR_DECIDES * out[i - 1];
    if (rc != 0 || !decides)
        return rc;
    /* every d-th sample even for a quantity at t_end: the stops keep the
     * tight solve's steps short, as the samples keep the run's */
    const size_t dt = sample_stride(samples, SWEEP_Q_MAX_R);
    req->sim.samples = (samples - 1) / dt + 1;
    return tight_bars(req, runs, dt, q, out, err);
}
