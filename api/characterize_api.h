/*
 * characterize_api.h - POST /api/v1/characterize and `mecanum-sim
 * characterize`: JSON in, the feedforward constants of model/characterize.h
 * out, for each model asked.
 *
 * Request: {"models": [...] (default all three, 1 to 3 different),
 * "robot", "drive" (motor, and optionally battery and current_limit; a
 * voltage or command, if given, is decoded and not used), "solver",
 * "tests": {ramp_rate, ramp_time, step_voltage, step_time, sample_rate}
 * (SysId's defaults)}.  The robot, drive and solver are decoded by
 * request.h's rules, so their errors name the same fields.  The decoded
 * req.sim's t_end and samples are those of the longer test, so that
 * request_cost.h's bounds hold for each of the runs.
 *
 * Ownership: api_characterize_free() releases a decoded request (accepts a
 * zeroed one) whether decoding succeeded or not; responses as handler.h.
 * Thread safety: api_characterize_model for different i may run at once.
 */
#ifndef MECANUM_CHARACTERIZE_API_H
#define MECANUM_CHARACTERIZE_API_H

#include <stddef.h>

#include "../model/characterize.h"
#include "handler.h"
#include "request.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct api_characterize {
    api_request req; /* models, robot, drive, solver */
    char_options tests;
} api_characterize;

int api_characterize_decode(const char *body, size_t len, const api_limits *lim,
                            api_characterize *out, api_error *err);
void api_characterize_free(api_characterize *c);

/* Runs models[i]'s six tests; 0, or a negative errno with *err filled. */
int api_characterize_model(const api_characterize *c, int i, char_result *out, api_error *err);

/* {"models": {name: {direction: {kS, kV, kA, r2, points}}}, "units", "tests"} */
int api_characterize_encode(const api_characterize *c, const char_result *res, api_response *out);

/* Decode, run every model in turn, encode: as api_handle. */
int api_characterize_handle(const char *body, size_t len, const api_limits *lim,
                            api_response *out);

#ifdef __cplusplus
}
#endif
#endif
