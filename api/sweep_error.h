/*
 * sweep_error.h - a divergence map cell's solver error bar (issue 24).
 *
 * A cell's value is a metric of two runs (sweep.h): the gap in the centre
 * of mass r = (x, y) (final_position, max_position), in psi (max_heading)
 * or in the wheel speeds w1..w4 (12) at t_end (final_wheel_speed).  The
 * bar is found in two stages, the second only where the first could
 * decide the cell's colour (the page colours a cell above 3 x its bar,
 * static/map_noise.js):
 *
 * 1. Loose: each run solved again with the method that ran
 *    (stats.method) at SWEEP_ERROR_LOOSEN x its tolerances, on every d-th
 *    sample (the last one only for a quantity at t_end, else the largest
 *    d <= SWEEP_ERROR_STRIDE dividing samples - 1).  The runs' largest
 *    differences to these, plus SWEEP_ERROR_LOOSE_ROUNDING x eps x size,
 *    summed over the two runs and divided by SWEEP_ERROR_MARGIN, bound the
 *    cell's error since | |a - b| - |a' - b'| | <= |a - a'| + |b - b'|.  It
 *    overstates it, 1e2-1e6x where the runs' steps are set by the sample
 *    spacing (then far more accurate than their tolerance says) or their
 *    errors cancel in the metric.
 * 2. Tight, where some model's value is at most SWEEP_ERROR_DECIDES x its
 *    loose bar: every run solved again at 1 / SWEEP_ERROR_TIGHTEN of its
 *    tolerances (rtol at least 1e-14), same method, same samples; the bar
 *    is how far the cell's metric moves (computed on those samples) plus
 *    the rounding floor SWEEP_ERROR_ROUNDING x eps x size (size: the larger
 *    of the two runs' quantity).  The metric, not each run, is compared, so
 *    errors the two runs share (a heading both models integrate alike)
 *    cancel as they do in the value.  The second solve is nearly exact
 *    beside the first, whatever makes the first's error (tolerance, sample
 *    spacing, rounding amplified by the dynamics), so the move is that
 *    error: no error-per-tolerance law is assumed (a 10x looser solve's
 *    move was 0.06-2e4x the true error on the motor-arc map, median 11x).
 *
 * Measured against runs at rtol 1e-12, atol 1e-14, verner87
 * (tests/test_sweep_error.c; bench/README.md, sections 5 and 25): on the
 * motor-arc map over v x omega (8x8, issue 24's item 2) and Figure 4 over
 * M2 x M3 (6x6), 3 x the bar covered the true error of every cell, and in
 * every cell within 10x of deciding its colour (value <= 30 bars) it was
 * at most 5.5x the larger of the true error and the rounding floor
 * 8192 eps x max(size, 1) (1.8e-12 of the quantity's size): 2.7-5.5x
 * (median 3x) the true error above that floor.  The floor: gaps that are
 * zero by the paper (Figure 4's heading) come out as pure rounding of up
 * to ~6000 eps x size against the tight run, and a floor of 4096 eps left
 * such a cell uncovered.  Where the loose bar decides (the value is above
 * 30 loose bars) the cell is coloured either way and keeps that bar, an
 * overstatement of up to 4e3x.  Cost (server CPU): the loose stage about
 * half the map's own solves, the tight one about as much as them where
 * it runs.  Limits: an error every solve shares (the model itself) is not
 * seen; a max_* metric's worst sample falling between the d-th samples is
 * judged at those; near a kink (a current limit switching) the move
 * overstated the error 55x in a compare.
 *
 * Threads: reentrant, like api_run_model.
 */
#ifndef MECANUM_SWEEP_ERROR_H
#define MECANUM_SWEEP_ERROR_H

#include "api_error.h"
#include "request.h"

#define SWEEP_ERROR_LOOSEN 10.0
#define SWEEP_ERROR_STRIDE 10
#define SWEEP_ERROR_LOOSE_ROUNDING 64.0
#define SWEEP_ERROR_TIGHTEN 1000.0
#define SWEEP_ERROR_DECIDES 30.0
/* the page's bound, 3 x the bar, gets a floor of 8192 eps x size */
#define SWEEP_ERROR_ROUNDING (8192.0 / 3.0)

/* The quantities a metric reads (api/sweep.h's sweep_metric, as an int so
 * that this header does not need sweep.h). */
typedef enum sweep_quantity { SWEEP_Q_FINAL_R = 0, SWEEP_Q_MAX_R, SWEEP_Q_PSI, SWEEP_Q_FINAL_W } sweep_quantity;

/*
 * For the runs of *req (runs[i] of req->models[i], all computed) and the
 * cell's values (values[i - 1] for model i), the error bar of each
 * non-reference model's cell: out[i - 1] for i = 1 .. model_count - 1.  *req is modified (its solver and samples) and must be
 * freed by the caller as usual.  Returns 0 or a negative errno with *err
 * filled as api_run_model does.
 */
int sweep_cell_errors(api_request *req, const sim_result *runs, sweep_quantity q, const double *values, double *out,
                      api_error *err);

/* The most bytes sweep_cell_errors holds at once for *req beside the runs
 * it is given: the tight solves' results and solver states, held together
 * (the loose ones run one at a time and are smaller). */
size_t sweep_cell_errors_bytes(const api_request *req, sweep_quantity q);

#endif
