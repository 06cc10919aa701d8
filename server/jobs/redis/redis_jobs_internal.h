/*
 * redis_jobs_internal.h - the state of the Redis job store, shared by its
 * files: redis_jobs.c (the store: create, stop, destroy, metrics),
 * redis_requests.c (the HTTP side: submit, info, result, cancel) and the
 * dispatcher thread (redis_dispatch_internal.h lists its parts).  Design,
 * threads and lock rule: redis_jobs.h.
 */
#ifndef MECANUM_REDIS_JOBS_INTERNAL_H
#define MECANUM_REDIS_JOBS_INTERNAL_H

#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <time.h>

#include "base/lock_order.h"
#include "sched/fair_queue.h"
#include "jobs/redis/client/redis_conn.h"
#include "redis_jobs.h"
#include "redis_scripts.h"

#define REDIS_WRITE_MAX 16 /* computed points written in one call at most (and the largest batch) */
#define REDIS_STAGING_TTL "60" /* seconds a submission's staged points outlive a failure */
#define REDIS_ORPHANS_MAX 16   /* jobs whose publication got no answer, to delete */

/* A job this replica knows of (every queued one, and those it still has
 * points of): its decoded sweep (dispatcher only). */
typedef struct rjob {
    char id[SWEEP_JOB_ID_LEN + 1];
    char points_key[FQ_KEY_MAX + 1]; /* "<client> sweeps" in the pool's fair queue */
    sweep sw;
    atomic_int cancel;   /* every running point of it watches this */
    int ended;           /* not queued any more in Redis (or unknown) */
    double deadline;     /* Unix seconds */
    size_t inflight;     /* its points read and not yet acknowledged */
    double last_used;    /* clock_mono_s() */
    char stream[RK_KEY_MAX]; /* its points: "mecanum:points:<id>" */
    char claim_cursor[48];   /* XAUTOCLAIM's, in that stream */
    int active;          /* in the last read of the active set (then in `order`) */
    int drained;         /* no new entry at the last read: not asked again until the next refresh */
    int touched;         /* this replica took a point of it */
    struct rjob *next;
} rjob;

/* One point taken from the stream, until acknowledged. */
typedef struct rpoint {
    pool_item item;      /* first: the pool hands us this pointer */
    struct redis_jobs *r;
    rjob *job;
    size_t k;
    size_t cost;         /* bytes its run holds (sweep_point_cost_bytes), reserved by the pool */
    char entry[48];      /* its stream entry id */
    int rc;              /* sweep_run_point's, filled by the worker */
    api_error err;
    double done_at;      /* clock_mono_s() when it joined `written` */
    struct rpoint *next; /* done, written or waiting list */
    struct rpoint *next_taken; /* dispatcher's list of every point it holds */
} rpoint;

struct redis_jobs {
    redis_jobs_config cfg;
    pool *workers;
    redis_resolver *resolver; /* the host's address, for both connections */
    pthread_t thread;
    int thread_started;
    atomic_int stopping;
    /* lock guards `done`, `in_pool` (workers hand points back) and `kick` */
    ms_mutex lock;
    pthread_cond_t wake;
    rpoint *done;
    size_t in_pool;
    /* the dispatcher thread's alone */
    redis_conn disp;
    rjob *cache;
    rpoint *waiting, *taken;
    rpoint *written, *written_tail; /* computed, to be written together, oldest first */
    size_t nwritten;
    double retry_at;      /* after a write-back Redis refused: not before this */
    size_t held;          /* points read and not yet acknowledged */
    rjob **order;         /* the queued jobs, by id: points are read from them in turn */
    size_t norder, order_cap;
    char turn[SWEEP_JOB_ID_LEN + 1]; /* the job read from last; the next read starts after it */
    int kick;             /* under lock: a job was submitted here, read at once */
    char submitted_seen[48]; /* the last entry of RK_SUBMITTED read */
    double next_claim, next_poll, next_heartbeat;
    /* the workers' (submit, result), under req_lock */
    ms_mutex req_lock;
    redis_conn req;
    char orphans[REDIS_ORPHANS_MAX][SWEEP_JOB_ID_LEN + 1]; /* under req_lock */
    size_t norphans;
    /* libmicrohttpd's thread's (info, cancel), under http_lock: never
     * behind a worker's 10000-point submission or result */
    ms_mutex http_lock;
    redis_conn http;
    /* /metrics */
    atomic_ulong computed, claimed, skipped, failed_points, cancels_seen, failed_jobs, handed_back;
};

/* out: "mecanum:<what>:<id>", RK_KEY_MAX bytes. */
static inline void redis_job_key(char *out, const char *what, const char *id)
{
    snprintf(out, RK_KEY_MAX, RK_PREFIX "%s:%s", what, id);
}

/* Unix seconds (job times are shared between machines). */
static inline double redis_wall_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/*
 * Ends job `id` as `status` (failed | cancelled) with err (failed: may be
 * NULL otherwise) if it is still queued; on conn.  Returns 1 if this call
 * ended it, 0 if it had ended already or is unknown, -ENOTCONN, or -EAGAIN
 * when Redis answered with an error (LOADING, BUSY, OOM...): not ended.
 */
int redis_job_end(redis_conn *c, const redis_jobs_config *cfg, const char *id, const char *status,
                  const api_error *err);

void *redis_dispatch_main(void *arg);

#endif
