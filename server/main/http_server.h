/*
 * http_server.h - the HTTP front of mecanum-sim (libmicrohttpd + pool).
 *
 * Files (each one idea):
 *   http_server.c      lifecycle: start, request completed, stop (below)
 *   routes.c           MHD's access handler: routing, a request's callbacks
 *   request_body.c     collecting (or discarding) a POST body
 *   replies.c          queueing responses: common headers, JSON errors
 *   response_gzip.c    gzip of prepared replies, under the budget
 *   get_endpoints.c    GET endpoints and static files
 *   submit.c           submit_and_suspend / complete_async: the one seam to
 *                      the workers and the suspend/resume gate
 *   simulations.c      simulate/compare: decode, one job per model, encode
 *   sweep_endpoints.c  POST /api/v1/sweep and the jobs API
 *   client_addr.c      who a request is from (peer or trusted proxy's report)
 *   conn_guard.c       slow clients, per-address cap, eviction (own watchdog)
 *   server_state.h     struct server and request_state
 *
 * Threads:
 *   - MHD's internal polling thread (epoll) runs every MHD callback: it
 *     reads bodies, decodes simulation requests (api/request.c), answers
 *     everything that needs no simulation, and for simulate/compare/sweep
 *     (and, with --redis, a job's result, rebuilt from Redis) suspends the
 *     connection and queues pool work (submit.h).
 *   - The pool's workers (server/sched/pool.c) run sim_run() with no lock held.
 *     The worker that finishes a request's last model encodes the response
 *     into a heap buffer (and gzips it if asked, response_gzip.h), then
 *     resumes the connection as its very last touch of the request; MHD's
 *     thread then queues that buffer.
 *   - The sweep dispatcher thread (server/jobs/sweep_jobs.c) completes
 *     synchronous sweeps the same way.
 *   - The connection watchdog (server/http/conn_guard.c) closes, by shutdown(2)
 *     of their sockets, connections that break a timing or rate rule.
 *   - The caller's thread (main) starts and stops the server.
 *
 * Lock rule: `inflight_lock` guards only the list of suspended simulations
 * (used to cancel them at shutdown); it is never held while calling MHD,
 * the pool or the solver.  Counters are atomics; the suspend/resume
 * handoff is the atomic gate of submit.h, not a lock.
 *
 * Lock order: the server's mutexes (server.inflight_lock, server.done_lock,
 * the connection guard's lock in conn_guard.c, the pool's lock in pool.c,
 * the budget's in budget.c, the sweep manager's lock in sweep_jobs.c) are
 * leaves: none is ever held while another is taken, nor while calling into
 * MHD (whose own locks we therefore never nest inside ours).  A new lock
 * must keep that, or state its place here.
 *
 * Ownership: a request_state is allocated on a request's first callback and
 * freed in MHD's request-completed callback.  While it is suspended, only
 * the workers (or the sweep dispatcher) touch it, and MHD cannot complete
 * it; after resume only MHD's thread does.  The body buffer belongs to the
 * state; the response buffer passes to MHD (MHD_RESPMEM_MUST_FREE, or a
 * reader callback with a free callback for bodies a slow reader could hold,
 * replies.c), which frees it when sent or when the connection is gone.
 *
 * Shutdown (server_stop), in this order; each step relies on the ones
 * before it:
 *   1. shutting_down = 1: /readyz answers 503 (the balancer stops sending),
 *      simulations and sweeps arriving now are refused early with 503
 *      shutting_down.  This check is only a shortcut: it races with a
 *      request that passed it just before, which step 3 catches.
 *   2. The listening socket stops accepting (MHD_quiesce_daemon, then
 *      shutdown(2)): new connections are refused; open keep-alive
 *      connections may still send requests.  The socket is closed only
 *      after MHD_stop_daemon in step 7, since MHD's thread may still use
 *      it until then.
 *   3. The submission gate closes (pool_shutdown): from here every
 *      submit_and_suspend fails with -EPIPE and its request is answered
 *      503 shutting_down, never suspended.  The gate is the pool's lock, so
 *      each request was either queued before this step (and is waited for
 *      in step 5) or refused; none can slip in after step 5 has seen the
 *      pool idle.  A scheduler in front of the pool must keep that property:
 *      after its close returns it accepts nothing, and what it accepted
 *      before reaches the pool or is completed with 503.
 *   4. Sweeps are cancelled (sweep_jobs_stop): waiting sweep clients get
 *      503 shutting_down and may retry on another replica; jobs are lost on
 *      restart anyway.
 *   5. Simulations in flight get `grace_s` to finish; then they are
 *      cancelled (answered 503 shutting_down, retryable) and the pool is
 *      waited on until idle.  Now every suspended connection has been
 *      completed and resumed (submit.h).
 *   6. Responses still being sent, and requests still uploading, get until
 *      `grace_s` after step 1 (at least SEND_FLOOR_S after step 5) to
 *      finish: on_completed signals when the last request state is freed.
 *   7. No request is suspended (checked with MS_INVARIANT); MHD_stop_daemon
 *      closes the connections left, then the sweep manager and the pool are
 *      destroyed.
 */
#ifndef MECANUM_HTTP_SERVER_H
#define MECANUM_HTTP_SERVER_H

#include "http/config.h"

typedef struct server server;

/* Starts listening and serving. Returns 0 or a negative errno; on failure
 * *out is NULL and a reason was printed to stderr. */
int server_start(const server_config *cfg, server **out);

/* The bound TCP port (useful with port 0). */
int server_port(const server *s);

/* Graceful stop as described above, then frees *s. Accepts NULL. */
void server_stop(server *s);

#endif
