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
 *   points:<id> stream, one entry {j: id, k: point} per point, read by its
 *               consumer group "workers" (one consumer per replica process
 *               that read from it); deleted when the job ends, so the
 *               points of a cancelled or failed job are never read.
 *   active      set of the queued jobs' ids: the streams to read from.
 *   submitted   stream (about 64 entries kept), one entry per job whose
 *               points are all queued: it wakes idle dispatchers.
 *   jobs        sorted set of kept job ids (cap: max_kept, cluster-wide).
 *   client:<c>  set of a client's unfinished job ids (cap: max_per_client).
 * Every key of a job expires (EXPIRE) deadline + ttl after submission and
 * ttl after the job ends.  Admission, a point's cells and the end of a job
 * are each one Lua script, so caps, "done" and the active set hold across
 * replicas.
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
 *   - Any other thread (MHD's, a worker decoding a sweep) submits, queries,
 *     fetches results and cancels through a second connection.
 *   - Redis's host name is looked up on a short-lived thread of its own
 *     (redis_resolve.h): neither connection waits for DNS, so a resolver
 *     that hangs costs a 503 queue_unavailable, never a held MHD thread.
 *
 * Lock rule: `req_lock` serialises the second connection (hiredis is not
 * thread-safe); the dispatcher's connection is touched by its thread only.
 * `lock` guards the local job cache, the done list and the counters; it is
 * never held while a point runs, while talking to Redis or while
 * submitting to the pool.  The two locks are never held together.  In
 * the lock order (server/README.md) `req_lock` is the outermost lock of
 * the server (LOCK_REDIS_REQUEST): a connect under it reads the
 * resolver's address, whose lock nests inside; `lock` is a leaf.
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
