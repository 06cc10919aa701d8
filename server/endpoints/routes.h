/*
 * routes.h - MHD's access handler: which endpoint a request is for, the
 * checks every POST passes before its body is read (method, Content-Type,
 * Content-Length), and the order of a request's callbacks:
 *
 *   1. first call (headers in): allocate the request_state, route; answer at
 *      once everything that needs no body (GET, HEAD, OPTIONS, errors);
 *   2. calls with upload data: collect the body (request_body.h);
 *   3. the call after the body: decode and start the work (simulations.h,
 *      sweep_endpoints.h), which suspends the connection;
 *   4. the call after the resume: send the prepared response (replies.h).
 */
#ifndef MECANUM_ROUTES_H
#define MECANUM_ROUTES_H

#include "http/server_state.h"

/* MHD_AccessHandlerCallback; cls is the server. */
enum MHD_Result on_request(void *cls, struct MHD_Connection *conn, const char *url,
                           const char *method, const char *version, const char *upload_data,
                           size_t *upload_size, void **con_cls);

#endif
