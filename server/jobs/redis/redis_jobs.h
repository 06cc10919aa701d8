/*
 * redis_jobs.h - asynchronous sweep jobs kept in Redis and computed by
 * every replica that shares it (--redis).  Without --redis, jobs stay in
 * memory (jobs/sweep_jobs.c) and none of this runs.  The server uses it
 * through job_store.h (redis_jobs_store).
 *
 * Data (every key starts with "mecanum:"; one Redis, not Redis Cluster):
 *   job:<id>    hash: spec (the sweep as JSON, axes as explicit values),
 *               client, token (lets another client delete it), status
 *               (queued | done | failed | cancelled; a queued
 *               job with points done reads "running"), points, done, models,
 *               created, deadline, finished (Unix seconds), err_* (failed).
 *   cells:<id>  string of packed doubles in host byte order: slot m of
 *               point k (sweep_slots: the models' metrics, then their error
 *               bars) is the 8 bytes at 8*(k*slots + m).
 *               SETRANGE writes a point's cells at once, so a point computed
 *               twice writes the same bytes twice.  8*points*slots bytes
 *               per job (10000 points x 1 model, 2 slots: 160 kB).
 *   seen:<id>   bitmap, bit k set when point k's cells are in: `done`
 *               counts each point once however often it was computed.
 *   staging:<id> the points stream while a submission writes it (expires
 *               after REDIS_STAGING_TTL): no dispatcher reads it; ADMIT_LUA
 *               renames it points:<id> when every point is in.
 *   points:<id> stream, one entry {j: id, k: point} per point, read by its
 *               consumer group "workers" (one consumer per replica process
 *               that read from it); deleted when the job ends, so the
 *               points of a cancelled or failed job are never read.
 *   active      set of the queued jobs' ids: the streams to read from.
 *   submitted   stream (about 64 entries kept), one entry per job whose
 *               points are all queued: it wakes idle dispatchers.
 *   jobs        sorted set of kept job ids (cap: max_kept, cluster-wide;
 *               full, a new job forgets the finished one that ended first,
 *               its client's own first, as the in-memory store does).
 *   client:<c>  set of a client's unfinished job ids (cap: max_per_client).
 * Every key expires: a job's deadline + ttl after submission and ttl after
 * the job ends (cells:<id> and seen:<id> take the record's expiry when the
 * first point creates them); jobs, active and submitted are pushed out to
 * deadline + ttl at each admission.  Admission, a point's cells and the
 * end of a job are each one Lua script, so caps, "done" and the active set
 * hold across replicas.
 *
 * Submission is atomic: the points are staged first, then one script
 * checks the caps and publishes the job whole (record, stream, group,
 * active set, wake-up), so no dispatcher sees a job with part of its
 * points.  A submission that fails before leaves only the staging, which
 * expires and holds no client slot; one whose publication got no answer
 * (it may have run) is deleted at this replica's next submission
 * (DROP_LUA), since its client was answered 503 and never saw the id.
 *
 * Fair sharing: a stream per job, not one for all, so that jobs take turns.
 * Each dispatcher re-reads the active set every POLL_S (sorted by id) and
 * fills its window from the jobs in turn, starting after the one it read
 * from last, each asked for its share of the room left: a job submitted
 * behind a 10000-point one starts at once and every queued job advances at
 * about the same rate.  Between jobs, not clients: the per-client cap on
 * unfinished jobs bounds one client's share, and within a replica the
 * pool's fair queue shares its workers between clients and single
 * requests as without Redis.
 *
 * Guarantees: points are computed at least once; an entry is acknowledged
 * (XACK, XDEL) in the same script that writes its cells, so a replica that
 * dies leaves its points pending in the group, and another replica takes
 * them (XAUTOCLAIM) once idle for claim_after_s.  A point delivered
 * MAX_DELIVERIES times without being written fails its job, saying so.
 * A replica that stops gracefully hands the points it holds back at once
 * (REQUEUE_LUA: each acknowledged and queued again as a new entry), so a
 * stop is not counted as a lost delivery and rolling restarts never fail
 * a job with point_lost.  Cells are checked when a result is read (finite,
 * >= 0, as many as the spec's points need): a job whose cells were changed
 * in Redis fails, saying so, instead of answering them.
 *
 * Threads:
 *   - One dispatcher thread (created here) owns its own Redis connection:
 *     it reads points while the window has room, submits them to the pool
 *     under "<client> sweeps" (the pool's fair queue shares workers with
 *     single requests), writes finished points back in batches (one call
 *     writes a batch's cells and reads the next points: round trips are
 *     most of the Redis path's cost), claims idle ones and
 *     every POLL_S re-reads the active set, so a cancel or failure seen
 *     anywhere stops its points here within POLL_S.  Holding no point, it
 *     waits in Redis (XREAD BLOCK on `submitted`) rather than sleeping.
 *   - The pool's workers run one point each (sweep_run_point) and hand the
 *     outcome back to the dispatcher; they never talk to Redis.
 *   - The pool's workers (decoding a sweep, rebuilding a result) submit
 *     jobs and read results through a second connection, `req`.
 *   - libmicrohttpd's thread reads a job's status and cancels through a
 *     third, `http`, so it never waits behind a worker's 10000-point
 *     submission or a result being read; only for its own round trip.
 *   - Redis's host name is looked up on a short-lived thread of its own
 *     (redis_resolve.h): neither connection waits for DNS, so a resolver
 *     that hangs costs a 503 queue_unavailable, never a held MHD thread.
 *
 * Lock rule: `req_lock` serialises the second connection and `http_lock`
 * the third (hiredis is not thread-safe); the dispatcher's connection is
 * touched by its thread only.  `lock` guards the done list, `in_pool` and
 * `kick`; it is never held while a point runs, while talking to Redis or
 * while submitting to the pool.  No two of the three are held together.
 * In the lock order (server/README.md) `req_lock` and `http_lock` are the
 * outermost locks of the server (LOCK_REDIS_REQUEST, never nested in each
 * other): a connect under either reads the resolver's address, whose lock
 * nests inside; `lock` is a leaf.
 *
 * Ownership: redis_jobs_submit copies what it needs; the caller keeps *s.
 * Results are copies in bulk memory (model/bulk.h) the caller bulk_free()s.
 *
 * Errors: -ENOTCONN when Redis cannot be reached (the caller answers 503
 * queue_unavailable); the connections come back by themselves.
 */
#ifndef MECANUM_REDIS_JOBS_H
#define MECANUM_REDIS_JOBS_H

#include <stddef.h>

#include "api/outbuf.h"
#include "api/request.h"
#include "api/sweep.h"
#include "api/sweep_job.h"
#include "jobs/job_store.h"
#include "sched/pool.h"
#include "jobs/redis/client/redis_url.h"

typedef struct redis_jobs redis_jobs;

typedef struct redis_jobs_config {
    redis_url url;
    double claim_after_s;  /* a pending point idle this long is taken over */
    size_t window;         /* this replica's points held at once (workers + batch) */
    size_t batch;          /* computed points written to Redis together */
    api_limits limits;     /* to decode a job's spec, as when it was accepted */
    size_t max_points;
    size_t max_per_client; /* unfinished jobs per client, cluster-wide (0: none) */
    size_t max_kept;       /* job records, cluster-wide */
    double ttl_s, deadline_s;
    char replica[160];     /* consumer name in the group; unique per process */
} redis_jobs_config;

#define REDIS_MAX_DELIVERIES 3

/* Sets the sizes that follow from the pool's: a batch of max(workers, 4)
 * points written together (at most REDIS_WRITE_MAX, one call's worth), a
 * window of workers + batch (so the workers stay busy while a batch
 * fills), and a consumer name made of served_by, the process id and a
 * random suffix.  The caller sets the rest. */
void redis_jobs_config_sizes(redis_jobs_config *cfg, unsigned workers, const char *served_by);

/* Starts the dispatcher (Redis may be down: it keeps trying).  0 or -errno. */
int redis_jobs_create(pool *workers, const redis_jobs_config *cfg, redis_jobs **out);

/* id, token: SWEEP_JOB_ID_LEN + 1 bytes each.  The deadline counts from
 * `arrived` (clock_mono_s; 0: now).  0, -EDQUOT (client cap), -EAGAIN
 * (kept jobs full of unfinished ones), -ENOTCONN, -ENOMEM, -EIO. */
int redis_jobs_submit(redis_jobs *r, const sweep *s, const char *client, double arrived, char *id, char *token);

/* 0, -ENOENT, -ENOTCONN, -EIO (a record that makes no sense). */
int redis_jobs_info(redis_jobs *r, const char *id, sweep_job_info *info);

/* As sweep_jobs_result: 0 with the grid, -EBUSY (see *info), -ENOENT,
 * -ENOTCONN, -ENOMEM, -EIO. */
int redis_jobs_result(redis_jobs *r, const char *id, sweep_job_info *info, char **body, size_t *len);

/* As sweep_jobs_cancel: 0 cancelled, 1 finished and forgotten, -ENOENT,
 * -EPERM (neither its client nor its token), -ENOTCONN. */
int redis_jobs_cancel(redis_jobs *r, const char *id, const char *client, const char *token, sweep_job_info *info);

/* This replica's gauges and counters (Prometheus text). */
void redis_jobs_write_metrics(redis_jobs *r, outbuf *b);

/* Joins the dispatcher after its points have come back (they stay pending
 * in Redis if not written: another replica takes them).  Idempotent. */
void redis_jobs_stop(redis_jobs *r);
void redis_jobs_destroy(redis_jobs *r);

/* r as the Redis job store (job_store.h); the handle owns r from here:
 * job_store_destroy destroys it. */
void redis_jobs_store(redis_jobs *r, job_store *out);

#endif
