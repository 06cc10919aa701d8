/*
 * handler.h - a whole request in one call: body in, status and body out,
 * no sockets and no threads.  The CLI and the fuzz targets use it; the server
 * runs the same three stages (decode, sim_run per model, encode) but spreads
 * them over its threads.
 *
 * Ownership: *out->body is bulk memory (model/bulk.h); the caller frees
 * it with api_response_free() (accepts NULL), or hands it on to be
 * released with bulk_free().
 */
#ifndef MECANUM_HANDLER_H
#define MECANUM_HANDLER_H

#include <stddef.h>

#include "request.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum api_format { API_JSON = 0, API_CSV } api_format;

typedef struct api_response {
    int status;               /* 200, or the error's status */
    const char *content_type; /* static string */
    char *body;
    size_t len;
    char code[32];            /* the error code when status != 200, else "" */
} api_response;

/*
 * Decodes, runs every model of the request in turn, encodes.  Returns 0 with
 * *out filled in every case but out-of-memory (-ENOMEM, then *out is empty).
 */
int api_handle(api_kind kind, const char *body, size_t len, const api_limits *lim,
               api_format format, api_response *out);

/* Runs the decoded request's models in turn; results[i] for models[i]. */
int api_run_all(const api_request *req, sim_result *results, api_error *err);

/*
 * Runs models[i] of *req into *result.  Returns 0, or a negative errno with
 * *err filled as the API documents (422 solver_failed/step_limit, 504
 * deadline_exceeded, 409 cancelled, 500).  Calls for different i, or
 * different requests, may run at once on different threads.
 */
int api_run_model(const api_request *req, int i, sim_result *result, api_error *err);

/* Frees results[0..count-1] (zeroed slots are fine). */
void api_results_free(sim_result *results, int count);

/* Encodes decoded request + results (all models present) into *out. */
int api_encode(const api_request *req, const sim_result *results, api_format format,
               api_response *out);
/* Encodes an error into *out. */
int api_encode_error(const api_error *err, api_response *out);

void api_response_free(api_response *r);

#ifdef __cplusplus
}
#endif
#endif
