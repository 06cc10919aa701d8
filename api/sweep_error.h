/*
 * sweep_error.h - a divergence map cell's solver error bar (issue 24).
 *
 * A cell's value is a metric of two runs (sweep.h).  Its error is bounded by
 * the sum of the two runs' own errors in the metric's quantity (the centre
 * of mass r = (x, y) for the position metrics, psi for max_heading, the
 * wheel speeds w1..w4 (12) at t_end for final_wheel_speed), since
 * | |a - b| - |a' - b'| | <= |a - a'| + |b - b'|.
 *
 * Each run's error is estimated by a second, cheaper solve of the same
 * model: the method that ran (stats.method), at SWEEP_ERROR_LOOSEN times its
 * tolerances (stats.rtol, stats.atol), on fewer samples: the last one only
 * for a quantity at t_end, else every d-th (the largest d <=
 * SWEEP_ERROR_STRIDE dividing samples - 1; fewer samples let the solver take
 * longer steps).  Where the error follows the tolerance, the second solve's
 * error is about SWEEP_ERROR_LOOSEN - 1 times the first's, so the two runs'
 * differences to their second solves, summed and divided by
 * SWEEP_ERROR_MARGIN, estimate the cell's error with a margin of about 4.
 * To it is added the rounding of the metric, SWEEP_ERROR_ROUNDING x eps x
 * the quantity's size (in each run).  The page colours a cell only above
 * 3 x its bar (static/map_noise.js).
 *
 * Measured against runs at rtol 1e-12, atol 1e-14, verner87
 * (tests/test_sweep_error.c: constant torques (102) and the motor-arc drive,
 * every metric; bench/README.md, section 5): 3 x the bar covered the true
 * error of every cell; the bar was 0.75-50x the true error on 80 % of the
 * motor drive's cells (median 10x).  It is far larger (1e2-1e6x) where the first solve is
 * much better than its tolerance (steps bound by the sample spacing) or the
 * true error is at rounding level: there it says "below about 1e-8 of the
 * path" rather than the true 1e-13.  Limits: an error both solves share (the
 * model itself, a kink both resolve alike) is not seen; a quantity whose
 * worst sample falls between the second solve's samples is judged at
 * those; the second solve costs about half the first (bench/README.md).
 *
 * Threads: reentrant, like api_run_model.
 */
#ifndef MECANUM_SWEEP_ERROR_H
#define MECANUM_SWEEP_ERROR_H

#include "api_error.h"
#include "request.h"

#define SWEEP_ERROR_LOOSEN 10.0
#define SWEEP_ERROR_STRIDE 10
#define SWEEP_ERROR_MARGIN 2.0
#define SWEEP_ERROR_ROUNDING 64.0

/* The quantities a metric reads (api/sweep.h's sweep_metric, as an int so
 * that this header does not need sweep.h). */
typedef enum sweep_quantity { SWEEP_Q_FINAL_R = 0, SWEEP_Q_MAX_R, SWEEP_Q_PSI, SWEEP_Q_FINAL_W } sweep_quantity;

/*
 * For the runs of *req (runs[i] of req->models[i], all computed), the
 * error bar of each non-reference model's cell: out[i - 1] for i = 1 ..
 * model_count - 1.  *req is modified (its solver and samples) and must be
 * freed by the caller as usual.  Returns 0 or a negative errno with *err
 * filled as api_run_model does.
 */
int sweep_cell_errors(api_request *req, const sim_result *runs, sweep_quantity q, double *out, api_error *err);

/* The most bytes sweep_cell_errors holds at once for *req beside the runs
 * it is given: one second solve's result and solver states (they run one
 * after another), for the model that needs the most. */
size_t sweep_cell_errors_bytes(const api_request *req, sweep_quantity q);

#endif
