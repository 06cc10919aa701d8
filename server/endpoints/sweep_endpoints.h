/*
 * sweep_endpoints.h - POST /api/v1/sweep and /api/v1/jobs/{id}[/result].
 *
 * A sweep's body is decoded on a worker (it validates the base once per
 * axis value: too much for MHD's thread) which hands the sweep to
 * server/jobs/sweep_jobs.c.  A job (Prefer: respond-async, or more than
 * sweep_sync_points points) is answered 202 + Location by that worker; a
 * synchronous sweep by the sweep dispatcher thread when its last point is
 * in.  Either completes the request through submit.h.  The jobs API is
 * answered on MHD's thread from the job table, except, with --redis, a
 * result: rebuilding it from Redis is work for a worker (below).
 */
#ifndef MECANUM_SWEEP_ENDPOINTS_H
#define MECANUM_SWEEP_ENDPOINTS_H

#include "http/server_state.h"

/* On MHD's thread with rs->body complete: submits the decoding to the pool
 * and suspends the connection, or answers 503. */
enum MHD_Result start_sweep(request_state *rs);

/* GET|HEAD|DELETE /api/v1/jobs/{id}, GET|HEAD /api/v1/jobs/{id}/result;
 * `id` is the URL after "/api/v1/jobs/".  With --redis, a result request
 * only notes its job (its part) here, in the request's first callback. */
enum MHD_Result serve_job(request_state *rs, const char *id, const char *method);

/* On MHD's thread, in a callback after the first (routes.c), for a result
 * noted by serve_job: submits its rebuild to the pool (it waits there like
 * any request of its client) and suspends the connection.  Not from the
 * first callback: a reply queued on resume in that state closes the
 * connection (no keep-alive), and the slow-client rules still count the
 * request as uploading until conn_track_waiting. */
enum MHD_Result start_remote_result(request_state *rs);

#endif
