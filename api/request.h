/*
 * request.h - JSON request bodies to model requests.
 *
 * One body shape serves the CLI and the server (see docs/api.md, "Request"):
 *   {"model"|"models", "robot", "torques", "initial", "t_end", "samples", "solver", "output"}
 * Decoding is strict: unknown fields, duplicate keys, wrong types, non-finite
 * or out-of-range numbers are rejected with an api_error naming the field in
 * dotted/indexed form (e.g. "torques.values[2][1]").
 *
 * Documented bounds (besides the server limits in api_limits):
 *   robot parameters in (0, 1e6];  |torque| <= 1e6 N m;  |knot time| <= 1e9 s;
 *   |frequency| <= 1e4 Hz;  |phase| <= 1e6 rad;  |initial value| <= 1e6;
 *   rtol in [1e-14, 1e-2];  atol in [1e-16, 1].
 *
 * Ownership: api_request_decode fills *out, which the caller releases with
 * api_request_free() (accepts NULL) whether decoding succeeded or not.
 * Thread-safe: decoding may run on several threads at once (simulations on
 * MHD's thread, sweeps on the workers).  cJSON's parser writes a global
 * error record on every call, so all parsing goes through api_json_parse
 * (json_parse.h), which serialises the parse call itself and never reads
 * that global.
 */
#ifndef MECANUM_REQUEST_H
#define MECANUM_REQUEST_H

#include <stddef.h>

#include <cjson/cJSON.h>

#include "../model/dynamics.h"
#include "../model/simulate.h"
#include "api_error.h"
#include "output.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct api_limits {
    size_t max_samples; /* default 100000 */
    double max_t_end;   /* default 3600 s */
    size_t max_knots;   /* default 10000 */
    long max_steps;     /* cap on solver.max_steps and its default; 2e6 */
    double deadline_s;  /* wall-clock limit per simulation; 0: none */
} api_limits;

void api_limits_default(api_limits *lim);

/* API_CHARACTERIZE: characterize_api.h decodes it, with its own rules. */
typedef enum api_kind { API_SIMULATE = 0, API_COMPARE, API_CHARACTERIZE } api_kind;

/* Most models one request runs (a comparison of all three). */
#define API_MAX_MODELS DYN_MODEL_COUNT

typedef struct api_request {
    api_kind kind;
    int model_count;                    /* 1 for simulate, 2..3 for compare */
    dyn_model models[DYN_MODEL_COUNT];  /* models[0] is the comparison's reference */
    sim_request sim;
    api_output output; /* the body's `output`; zero (everything, shortest digits) without it */
} api_request;

/*
 * Decodes `len` bytes of `body` (need not be NUL-terminated; may contain
 * anything).  Returns 0, or -EINVAL with *err filled (status 400 or 422), or
 * -ENOMEM (err: 500).
 */
int api_request_decode(const char *body, size_t len, api_kind kind, const api_limits *lim,
                       api_request *out, api_error *err);

/* Same, from an already parsed tree (used by sweeps, presets and
 * characterisations), except that `output` is refused (422 unknown_field
 * naming "output"): what it selects is a reply's series, which these have
 * not. */
int api_request_decode_tree(const cJSON *root, api_kind kind, const api_limits *lim,
                            api_request *out, api_error *err);

void api_request_free(api_request *r);

/*
 * Checks that len bytes are UTF-8 without NUL or control bytes other than
 * tab, LF, CR.  Returns 0, or -EILSEQ with *bad set to the first bad offset.
 */
int api_text_check(const char *s, size_t len, size_t *bad);

#ifdef __cplusplus
}
#endif
#endif
