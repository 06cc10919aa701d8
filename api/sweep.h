/*
 * sweep.h - divergence maps: one or two parameters of a compare request
 * swept over a grid, one metric per cell (POST /api/v1/sweep).
 *
 *   {"base": <compare request>,
 *    "parameters": [{"path": "/torques/values/0", "from": -0.1, "to": 0.1, "steps": 41},
 *                   {"path": "/robot/m0", "values": [2, 3, 4]}],
 *    "metric": "final_position"}
 *
 * Each path is a JSON Pointer (RFC 6901) into the base request; it must end
 * at a number, or at a missing member of an object (e.g. /robot/m0 when the
 * base gives no robot), created on the way.  Metrics, of each non-reference
 * model against the reference (the base's first model; default exact vs
 * approximate): final_position, max_position (m), max_heading (rad),
 * final_wheel_speed (largest |w_i - w_i,ref| at t_end, rad/s).
 *
 * Memory stays O(base + grid): the sweep keeps the base tree and builds
 * each point's request when that point runs (sweep_run_point).  Decoding
 * validates the base and every value of each axis (with the other
 * parameters at their first value), so a bad value is refused up front with
 * the parameter at fault.  A rule that ties the two parameters together
 * (e.g. two knot times that must stay ordered) can still fail at one point;
 * sweep_run_point then reports that point.
 *
 * Threads: after decoding, sweep_run_point may run for different points on
 * different threads at once; it only reads the base and writes its own
 * grid cells.
 *
 * Ownership: sweep_decode fills *out; sweep_free releases it (accepts NULL).
 */
#ifndef MECANUM_SWEEP_H
#define MECANUM_SWEEP_H

#include <stddef.h>

#include "api_error.h"
#include "outbuf.h"
#include "request.h"

typedef enum sweep_metric {
    SWEEP_FINAL_POSITION = 0, SWEEP_MAX_POSITION, SWEEP_MAX_HEADING, SWEEP_FINAL_WHEEL_SPEED,
    SWEEP_METRIC_COUNT
} sweep_metric;

#define SWEEP_MAX_PARAMETERS 2

typedef struct sweep {
    int nparams;
    char paths[SWEEP_MAX_PARAMETERS][256];
    size_t n[SWEEP_MAX_PARAMETERS]; /* values per axis; n[1] = 1 with one parameter */
    double *axis[SWEEP_MAX_PARAMETERS];
    sweep_metric metric;
    size_t points;           /* n[0] * n[1], row-major (first parameter slowest) */
    cJSON *base;             /* the base compare request (owned) */
    api_limits limits;
    const atomic_int *cancel; /* if set by the caller, every point's runs stop on it */
    void (*yield)(void *ctx); /* if set by the caller, every point's solver yield hook */
    void *yield_ctx;
    int model_count;         /* of the base: reference + others */
    dyn_model models[DYN_MODEL_COUNT];
    double *grid;            /* sweep_slots() x points, NaN until computed: the cells
                                of each non-reference model, then their error bars */
} sweep;

/* Decodes and validates; at most max_points points.  The base is decoded
 * n[0] + n[1] times, so a body of len bytes costs about len * (n[0] + n[1])
 * work: more than SWEEP_MAX_DECODE_BYTES of it is refused (422
 * limit_exceeded).  Returns 0 or -EINVAL (err filled, 400/422) or -ENOMEM. */
#define SWEEP_MAX_DECODE_BYTES ((size_t)64 << 20)
int sweep_decode(const char *body, size_t len, const api_limits *lim, size_t max_points, sweep *out,
                 api_error *err);

/* sweep_decode without checking each axis value against the base (the
 * n[0] + n[1] decodes, up to SWEEP_MAX_DECODE_BYTES of work; only point 0
 * is decoded, for the sweep's models): for a spec a replica of this
 * service wrote after its sweep_decode accepted it, the job's copy in
 * Redis.  The structure is still checked; a point that is not valid fails
 * when it runs (sweep_point_request validates every point). */
int sweep_decode_trusted(const char *body, size_t len, const api_limits *lim, size_t max_points, sweep *out,
                         api_error *err);

/* Bytes decoding a body of len bytes holds at once, an upper bound for
 * admission by cost (request_cost.h): the parse tree (a cJSON node, 64
 * bytes and malloc's 16, per at least two bytes of text: 40 per byte), a
 * point's copy of the base tree (the same again, at most) and the decoded
 * axes and request (a double per two bytes: 4 per byte). */
#define SWEEP_DECODE_BYTES_PER_BYTE 84
size_t sweep_decode_cost_bytes(size_t len);

/* The most bytes sweep_write_json writes for a sweep of `points` points:
 * per point, at most 2 x (DYN_MODEL_COUNT - 1) cells and two axis values
 * of at most 26 characters each (a shortest double and its separator), and
 * a row's brackets. */
size_t sweep_json_bound_bytes(size_t points);

/* Builds point k's compare request into *out (released by the caller with
 * api_request_free, also on failure).  Returns 0, -EINVAL or -ENOMEM with
 * *err filled, naming the point. */
int sweep_point_request(const sweep *s, size_t k, api_request *out, api_error *err);

/* Slots per point: 2 x (model_count - 1), each model's value, then each
 * model's error bar (sweep_error.h). */
size_t sweep_slots(const sweep *s);

/* Runs every model of point k, then the cheaper second solves of
 * sweep_error.h, and stores its metrics and their error bars in the grid.  Returns 0
 * or a negative errno with *err filled (as api_run_model: 422, 504, 409...). */
int sweep_run_point(sweep *s, size_t k, api_error *err);

/* The most bytes sweep_run_point(s, k) holds at once: every model's result
 * and solver states, the divergences, and one error-bar solve
 * (sweep_error.h), for admission by cost (request_cost.h).  Builds the
 * point's request to know it (the points of a sweep over /samples differ);
 * 0 for a point that cannot be built (it fails at once when run).  Any
 * thread, like sweep_run_point. */
size_t sweep_point_cost_bytes(const sweep *s, size_t k);

/* {"reference", "metric", "parameters": [paths], "axes": [[...]...],
 *  "grid": {model: [[row]...]}, "error": {model: [[row]...]}}
 * error: each cell's solver error bar, in the metric's unit (sweep_error.h). */
int sweep_write_json(outbuf *b, const sweep *s);

const char *sweep_metric_name(sweep_metric m);
void sweep_free(sweep *s);

/* A fingerprint of the base request (FNV-1a of its compact JSON): sweeps
 * with equal keys run the same compare at every point but for the swept
 * values.  0 when out of memory (or no base). */
unsigned long long sweep_base_key(const sweep *s);

#endif
