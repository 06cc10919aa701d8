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
 * Fair sharing: all sweeps together keep at most `window` points in the pool
 * (queued or running), and each new point goes to the sweep with the fewest
 * points in flight, ties to the one served longest ago.  A single simulation
 * arriving meanwhile waits behind at most `window` points, never behind a
 * whole sweep, and two sweeps progress at the same rate.  When the pool's
 * queue is full (single requests), the dispatcher retries a few ms later.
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
 */
#ifndef MECANUM_SWEEP_JOBS_H
#define MECANUM_SWEEP_JOBS_H

#include <stddef.h>

#include "../api/api_error.h"
#include "../api/outbuf.h"
#include "../api/sweep.h"
#include "../api/sweep_job.h"
#include "pool.h"

typedef struct sweep_jobs sweep_jobs;

typedef struct sweep_jobs_config {
    size_t window;       /* points in the pool at once, over all sweeps (>= 1) */
    size_t max_active;   /* sweeps queued or running, sync and async together */
    size_t max_kept;     /* asynchronous job records, finished ones included */
    double ttl_s;        /* a finished job is forgotten this long after it ended */
    double sync_deadline_s;  /* wall-clock limit of a synchronous sweep */
    double async_deadline_s; /* wall-clock limit of an asynchronous job */
} sweep_jobs_config;

/*
 * Called once per synchronous sweep, on the dispatcher thread, with the HTTP
 * status and a malloc'd JSON body (the grid, or an error; NULL if out of
 * memory) that the callee owns.  503 shutting_down when the server stops.
 */
typedef void (*sweep_done_fn)(void *ctx, int status, char *body, size_t len);

/* Starts the dispatcher.  Returns 0, -EINVAL, -ENOMEM or a negated pthread
 * error; on failure *out is NULL. */
int sweep_jobs_create(pool *workers, const sweep_jobs_config *cfg, sweep_jobs **out);

/*
 * Takes *s (decoded, not yet run).  With done == NULL the sweep is an
 * asynchronous job and its id is written to id (SWEEP_JOB_ID_LEN + 1 bytes);
 * otherwise done(ctx, ...) will be called exactly once.  Returns 0; -EAGAIN
 * when max_active sweeps are running or max_kept jobs are kept; -EPIPE after
 * sweep_jobs_stop; -ENOMEM.  On failure *s is left to the caller.
 */
int sweep_jobs_submit(sweep_jobs *m, sweep *s, sweep_done_fn done, void *ctx, char *id);

/* Fills *info.  Returns 0 or -ENOENT (unknown or expired id). */
int sweep_jobs_info(sweep_jobs *m, const char *id, sweep_job_info *info);

/*
 * A finished job's result: *body (malloc'd copy, the caller frees) is the
 * grid for SWEEP_DONE.  Returns 0; -EBUSY if not finished or not done (then
 * *info says which); -ENOENT; -ENOMEM.
 */
int sweep_jobs_result(sweep_jobs *m, const char *id, sweep_job_info *info, char **body, size_t *len);

/*
 * DELETE: an unfinished job is cancelled (its points stop, workers freed)
 * and kept as "cancelled" until it expires; returns 0.  A finished job is
 * forgotten; returns 1.  -ENOENT if unknown.  *info is the state after.
 */
int sweep_jobs_cancel(sweep_jobs *m, const char *id, sweep_job_info *info);

/* Sweeps queued or running, and job records kept. */
void sweep_jobs_counts(sweep_jobs *m, size_t *active, size_t *kept);

/*
 * Refuses new sweeps, cancels every unfinished one (synchronous ones get
 * 503 shutting_down), waits until their points have left the pool and joins
 * the dispatcher.  Idempotent.  The pool must still be running.
 */
void sweep_jobs_stop(sweep_jobs *m);

/* Stops (if needed) and frees everything.  Accepts NULL. */
void sweep_jobs_destroy(sweep_jobs *m);

#endif
