/*
 * http_server.h - the HTTP front of mecanum-sim (libmicrohttpd + pool).
 *
 * Threads:
 *   - MHD's internal polling thread (epoll) runs every MHD callback: it
 *     reads bodies, decodes requests (api/request.c), answers everything
 *     that needs no simulation, and for simulate/compare suspends the
 *     connection and queues one pool job per model.
 *   - The pool's workers (server/pool.c) run sim_run() with no lock held.
 *     The worker that finishes a request's last model encodes the response
 *     into a heap buffer, then resumes the connection as its very last
 *     touch of the request; MHD's thread then queues that buffer.
 *   - Sweeps (POST /api/v1/sweep): the body is decoded on a worker (it
 *     validates the base once per axis value, too much for MHD's thread),
 *     which hands the sweep to server/sweep_jobs.c.  A job is answered 202
 *     by that worker; a synchronous sweep by the sweep dispatcher thread
 *     when its last point is in.  Either resumes the connection as above.
 *     /api/v1/jobs/... is answered on MHD's thread from the job table.
 *   - The caller's thread (main) starts and stops the server.
 *
 * Lock rule: `inflight_lock` guards only the list of suspended requests
 * (used to cancel them at shutdown); it is never held while calling MHD,
 * the pool or the solver.  Counters are atomics.
 *
 * Ownership: a request_state is allocated on a request's first callback and
 * freed in MHD's request-completed callback.  While it is suspended, only
 * the workers touch it, and MHD cannot complete it; after resume only MHD's
 * thread does.  The body buffer belongs to the state; the response buffer
 * passes to MHD (MHD_RESPMEM_MUST_FREE), which frees it.
 *
 * Shutdown (server_stop): readiness turns 503, the listening socket closes,
 * sweeps are cancelled at once (waiting sweep clients get 503), in-flight
 * simulations get `grace_s` to finish, then are cancelled; every suspended
 * connection is resumed by its worker before MHD_stop_daemon.
 */
#ifndef MECANUM_HTTP_SERVER_H
#define MECANUM_HTTP_SERVER_H

#include "config.h"

typedef struct server server;

/* Starts listening and serving. Returns 0 or a negative errno; on failure
 * *out is NULL and a reason was printed to stderr. */
int server_start(const server_config *cfg, server **out);

/* The bound TCP port (useful with port 0). */
int server_port(const server *s);

/* Graceful stop as described above, then frees *s. Accepts NULL. */
void server_stop(server *s);

#endif
