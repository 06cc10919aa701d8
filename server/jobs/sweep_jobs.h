/*
 * sweep_jobs.h - divergence-map sweeps running on the worker pool, either
 * for a waiting connection (synchronous) or as jobs with an id (asynchronous).
 *
 * Threads:
 *   - One dispatcher thread, owned by the manager, feeds sweep points to the
 *     pool, enforces deadlines and expiry, and finishes sweeps: it encodes
 *     each finished sweep's result and, for a synchronous one, hands it to the
 *     caller's done callback.
 *   - The pool's workers run one point each (sweep_run_point, no lock held)
 *     and report back.
 *   - Any thread (the server's MHD thread) submits, queries and cancels.
 *
 * Sharing: all sweeps together keep at most `window` points in the pool
 * (queued or running), each point queued under its sweep's client in the
 * pool's fair queue, so a single simulation arriving meanwhile waits behind
 * at most `window` points, never behind a whole sweep.  Among sweeps, the
 * synchronous ones (a client is waiting) go first, earliest deadline first,
 * so they finish one after another; asynchronous jobs share the rest
 * equally (fewest points in flight, then served longest ago).  A synchronous
 * sweep that, at each sweep's own measured time per point, cannot finish by
 * its deadline behind the sweeps due before it is refused (503 busy with the
 * estimate) instead of failing everyone at the deadline: before it starts
 * if the sweeps ahead alone cannot, else once its own points are timed and
 * it overshoots by a quarter.  A sweep's points are never priced at an
 * unlike sweep's: a light sweep after a heavy one is not refused for the
 * heavy one's cost; one not yet timed is priced as a timed sweep of the
 * same base is (sweep_base_key), so a class running one scenario is
 * refused up front when it cannot all finish in time.
 * When the pool's queue is full, the dispatcher retries a few ms later.
 *
 * Lock rule: one mutex guards the job list, every job's counters and status,
 * and the manager's counters.  It is never held while running a point,
 * submitting to the pool, encoding a result or calling the done callback.
 * A job's grid cells are written by the worker running that point only.
 *
 * Ownership: sweep_jobs_submit takes the sweep (the caller's struct is
 * zeroed).  A synchronous sweep is freed by the dispatcher right after its
 * done callback, which receives the response body and owns it from then on.
 * An asynchronous job keeps its encoded result until it expires (`ttl_s`
 * after it finished) or is deleted; jobs live in memory only and are lost
 * when the server restarts.
 *
 * As a job store (job_store.h, sweep_jobs_store) it is the "memory" one.
 * With --redis the server uses the Redis store (redis/redis_jobs.h) for
 * jobs instead, and this engine runs synchronous sweeps only.
 */
#ifndef MECANUM_SWEEP_JOBS_H
#define MECANUM_SWEEP_JOBS_H

#include <stdatomic.h>
#include <stddef.h>

#include "api/api_error.h"
#include "api/outbuf.h"
#include "api/sweep.h"
#include "api/sweep_job.h"
#include "sched/fair_queue.h"
#include "sched/pool.h"
#include "job_store.h"

typedef struct sweep_jobs sweep_jobs;

typedef struct sweep_jobs_config {
    size_t window;       /* points in the pool at once, over all sweeps (>= 1) */
    size_t max_active;   /* sweeps queued or running, sync and async together */
    size_t max_per_client; /* of them, from one client (0: no cap) */
    size_t max_kept;     /* asynchronous job records; when full, a new job makes
                          * room by forgetting the finished one that ended first
                          * (the same client's first), never an unfinished one */
    double ttl_s;        /* a finished job is forgotten this long after it ended */
    double sync_deadline_s;  /* wall-clock limit of a synchronous sweep */
    double async_deadline_s; /* wall-clock limit of an asynchronous job */
    int keep_gzip;       /* also keep a gzip copy of a job's result (--api-gzip) */
} sweep_jobs_config;

/*
 * Called once per synchronous sweep, on the dispatcher thread, with the HTTP
 * status and a JSON body in bulk memory (the grid, or an error; NULL if out of
 * memory) that the callee owns.  503 shutting_down when the server stops,
 * or 503 busy when it was refused before it started because it could not
 * finish by its deadline; retry_after_s is then the estimate (else 0).
 */
typedef void (*sweep_done_fn)(void *ctx, int status, char *body, size_t len,
                              unsigned retry_after_s);

/* Starts the dispatcher.  Returns 0, -EINVAL, -ENOMEM or a negated pthread
 * error; on failure *out is NULL. */
int sweep_jobs_create(pool *workers, const sweep_jobs_config *cfg, sweep_jobs **out);

/*
 * Takes *s (decoded, not yet run) from `client` (the fairness key, as for
 * the pool) whose request arrived at `arrived` (clock_mono_s; 0: now): its
 * deadline counts from there, so a decode that waited in the queue does
 * not restart it.  With done == NULL the sweep is an asynchronous job and its id
 * is written to id (SWEEP_JOB_ID_LEN + 1 bytes); otherwise done(ctx, ...)
 * will be called exactly once; a synchronous sweep whose *abandon (NULL:
 * none) becomes 1 before it finishes is cancelled within a second (its
 * client hung up: conn_guard.h) and done gets 499 client_closed; abandon
 * is read only until done is called.  Returns 0; -EDQUOT when the client has
 * max_per_client sweeps queued or running; -EAGAIN when max_active are, or
 * max_kept jobs are kept and none of them has finished; -EPIPE after
 * sweep_jobs_stop; -ENOMEM.  On failure *s is left to the caller.
 */
int sweep_jobs_submit(sweep_jobs *m, sweep *s, const char *client, double arrived, sweep_done_fn done, void *ctx,
                      const atomic_int *abandon, char *id);

/* Fills *info.  Returns 0 or -ENOENT (unknown or expired id). */
int sweep_jobs_info(sweep_jobs *m, const char *id, sweep_job_info *info);

/*
 * A finished job's result: *body (a copy in bulk memory, the caller
 * bulk_free()s it) is the
 * grid for SWEEP_DONE; with gzip_ok, its gzip stream when one was kept
 * (jobs whose grid is worth compressing), and then *gzipped = 1.
 * Returns 0; -EBUSY if not finished or not done (then *info says which);
 * -ENOENT; -ENOMEM.
 */
int sweep_jobs_result(sweep_jobs *m, const char *id, sweep_job_info *info, int gzip_ok, char **body,
                      size_t *len, int *gzipped);

/*
 * DELETE: an unfinished job is cancelled (its points stop, workers freed)
 * and kept as "cancelled" until it expires; returns 0.  A finished job is
 * forgotten; returns 1.  -ENOENT if unknown; -EPERM (nothing changed)
 * unless `client` submitted it or `token` (NULL: none) is its token (given
 * out by the job store's submit).  *info is the state after.
 */
int sweep_jobs_cancel(sweep_jobs *m, const char *id, const char *client, const char *token, sweep_job_info *info);

/* Sweeps queued or running, and job records kept (in this process). */
void sweep_jobs_counts(sweep_jobs *m, size_t *active, size_t *kept);

/* The engine as the memory job store (job_store.h).  The handle does not
 * own m: the server stops and destroys the engine itself. */
void sweep_jobs_store(sweep_jobs *m, job_store *out);

/*
 * Refuses new sweeps, cancels every unfinished one (synchronous ones get
 * 503 shutting_down), waits until their points have left the pool and joins
 * the dispatcher.  Idempotent.  The pool must still be running.
 */
void sweep_jobs_stop(sweep_jobs *m);

/* Stops (if needed) and frees everything.  Accepts NULL. */
void sweep_jobs_destroy(sweep_jobs *m);

#endif
