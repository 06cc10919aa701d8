/*
 * api_error.h - the one error shape of the API and the CLI:
 *     {"error": {"code": "...", "message": "...", "field": "..."}}
 * with an HTTP status the server uses as is (the CLI exits 2 on a 4xx, but 1
 * on solver_failed, step_limit, deadline_exceeded and any 5xx).
 *
 * Codes (status):
 *   invalid_json (400)     body is not UTF-8 JSON text, or has control bytes
 *                          (not when cJSON runs out of memory parsing it:
 *                          that is internal, json_parse.h)
 *   invalid_type (422)     a field has the wrong JSON type
 *   missing_field (422)    a required field is absent
 *   unknown_field (422)    a field the API does not define (typos are not
 *                          silently ignored)
 *   invalid_value (422)    a value outside its documented range or rule
 *   limit_exceeded (422)   a value above a server limit (samples, t_end, ...)
 *   unknown_model (422)    a model name that does not exist
 *   solver_failed (422), step_limit (422), deadline_exceeded (504),
 *   cancelled (409), internal (500), and the server's own (404, 405, 413,
 *   415, 503).
 */
#ifndef MECANUM_API_ERROR_H
#define MECANUM_API_ERROR_H

#include "outbuf.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct api_error {
    int status;
    char code[32];
    char message[256];
    char field[128]; /* empty when no single field is at fault */
} api_error;

void api_error_set(api_error *e, int status, const char *code, const char *field,
                   const char *fmt, ...) __attribute__((format(printf, 5, 6)));
/* Maps a sim_run() return code and message to an api_error. */
void api_error_from_sim(api_error *e, int rc, const char *message);
/* Writes the error object (no trailing newline). */
void api_error_write_json(outbuf *b, const api_error *e);
/* Just the inner {"code", "message"[, "field"]} object. */
void api_error_write_json_object(outbuf *b, const api_error *e);

#ifdef __cplusplus
}
#endif
#endif
