/*
 * response.h - simulation results to JSON and CSV.
 *
 * JSON (simulate): {"model", "robot", "series": {name: [...]}, "units": {name: unit},
 *                   "stats": {...}}
 * JSON (compare):  {"reference": name, "runs": {name: <simulate object>},
 *                   "divergence": {other: {"position": [...], "heading": [...],
 *                   "max_position", "final_position", "max_heading", "final_heading"}}}
 * CSV: header row of series names, one row per sample; compare prepends a
 * `model` column and stacks the runs, leaving F1..F4 empty for the models
 * that do not have them.
 *
 * Numbers are written in the shortest form that reads back to the same
 * double (outbuf_double); the series are written straight into the buffer
 * (no cJSON tree), so output costs what formatting the digits costs.
 * The request's `output` (output.h) picks the series (JSON and CSV, in
 * their usual order whatever the request's order), drops a comparison's
 * divergence arrays, and rounds series and divergence arrays to its digits;
 * robot, stats and the divergence scalars stay exact.
 *
 * Each function appends to *b and returns 0, or -ENOMEM if the buffer failed
 * (hit its cap or ran out of memory); -EINVAL for mismatched runs.
 */
#ifndef MECANUM_RESPONSE_H
#define MECANUM_RESPONSE_H

#include "../model/simulate.h"
#include "outbuf.h"
#include "request.h"

#ifdef __cplusplus
extern "C" {
#endif

int api_write_simulate_json(outbuf *b, const api_request *req, const sim_result *r);
int api_write_compare_json(outbuf *b, const api_request *req, const sim_result *runs);
int api_write_simulate_csv(outbuf *b, const api_request *req, const sim_result *r);
int api_write_compare_csv(outbuf *b, const api_request *req, const sim_result *runs);

/* Upper bound on the whole response to *req (JSON or CSV), with its
 * `output` (fewer series, fewer digits: a smaller bound); the encoder
 * reserves exactly this once and never grows past it. */
size_t api_response_bound(const api_request *req);

#ifdef __cplusplus
}
#endif
#endif
