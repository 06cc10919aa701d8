/*
 * job_store.h - where asynchronous sweep jobs live: one interface, two
 * stores behind it.
 *
 *   memory  the jobs of this process (jobs/sweep_jobs.h), computed on its
 *           own workers, lost when it restarts;
 *   redis   jobs in a Redis that replicas share (jobs/redis/redis_jobs.h,
 *           --redis), computed by every replica.
 *
 * The server picks one store at start (main/http_server.c) and the jobs
 * API (endpoints/sweep_endpoints.c) talks to that store only: no caller
 * branches on which one it is.  The one difference a caller must honour is
 * `result_is_work`: a Redis result is rebuilt at every call (the job's
 * spec decoded, its cells encoded), work for a worker, not for MHD's
 * thread.  Synchronous sweeps, for a waiting connection, always run in the
 * in-memory engine (sweep_jobs_submit with a done callback); they are not
 * jobs and have no id.
 *
 * Thread safety: every operation may be called from any thread at any time
 * between the store's creation and job_store_stop; each store serialises
 * internally (see its header for its locks).
 *
 * Ownership: job_store_submit takes *s when it returns 0 (the caller's
 * struct is zeroed or freed); on failure *s is left to the caller.  Bodies
 * returned by job_store_result are bulk memory (model/bulk.h) and the
 * caller releases them with bulk_free.
 * The store owns its implementation: job_store_destroy frees it (for the
 * memory store, the engine is owned by the server and outlives the store's
 * handle, so destroy does nothing there).
 *
 * Deleting a job takes its submitter (the same client identity, as the
 * per-client caps count it) or its token, returned once at creation:
 * ids are unguessable, but they travel in links and logs.
 *
 * Errors (negated errno): -ENOENT unknown, expired or deleted id; -EPERM a
 * DELETE by neither the submitter nor the token's holder; -EBUSY a
 * result asked of a job not done (then *info says why); -EDQUOT the
 * client's cap on unfinished jobs; -EAGAIN the store is full of unfinished
 * jobs; -EPIPE stopping; -ENOMEM; and from a shared store -ENOTCONN (its
 * backend cannot be reached: retry) and -EIO (a record that makes no sense).
 */
#ifndef MECANUM_JOB_STORE_H
#define MECANUM_JOB_STORE_H

#include <stddef.h>

#include "api/outbuf.h"
#include "api/sweep.h"
#include "api/sweep_job.h"

typedef struct job_store_ops {
    const char *name; /* "memory" or "redis", for logs */
    int result_is_work; /* 1: result() is up to SWEEP_MAX_DECODE_BYTES of work */
    /* id, token: SWEEP_JOB_ID_LEN + 1 bytes each, written on success; the
     * token lets a client other than the submitter delete the job.
     * arrived: when the request arrived (clock_mono_s; 0: now): the job's
     * deadline counts from there, not from when its decode got a worker. */
    int (*submit)(void *impl, sweep *s, const char *client, double arrived, char *id, char *token);
    int (*info)(void *impl, const char *id, sweep_job_info *info);
    /* With gzip_ok the store may return a gzip stream it kept (*gzipped = 1). */
    int (*result)(void *impl, const char *id, sweep_job_info *info, int gzip_ok, char **body,
                  size_t *len, int *gzipped);
    /* 0: an unfinished job is now cancelled; 1: a finished one is forgotten;
     * -EPERM: `client` is not its submitter and `token` (NULL: none) not its. */
    int (*cancel)(void *impl, const char *id, const char *client, const char *token, sweep_job_info *info);
    /* Appends the store's own gauges and counters (Prometheus text). */
    void (*write_metrics)(void *impl, outbuf *b);
    void (*stop)(void *impl);
    void (*destroy)(void *impl);
} job_store_ops;

typedef struct job_store {
    const job_store_ops *ops;
    void *impl;
} job_store;

static inline int job_store_submit(const job_store *js, sweep *s, const char *client, double arrived, char *id,
                                   char *token)
{
    return js->ops->submit(js->impl, s, client ? client : "", arrived, id, token);
}
static inline int job_store_info(const job_store *js, const char *id, sweep_job_info *info)
{
    return js->ops->info(js->impl, id, info);
}
static inline int job_store_result(const job_store *js, const char *id, sweep_job_info *info, int gzip_ok,
                                   char **body, size_t *len, int *gzipped)
{
    return js->ops->result(js->impl, id, info, gzip_ok, body, len, gzipped);
}
static inline int job_store_cancel(const job_store *js, const char *id, const char *client, const char *token,
                                   sweep_job_info *info)
{
    return js->ops->cancel(js->impl, id, client ? client : "", token, info);
}
static inline void job_store_write_metrics(const job_store *js, outbuf *b)
{
    js->ops->write_metrics(js->impl, b);
}
static inline int job_store_result_is_work(const job_store *js)
{
    return js->ops->result_is_work;
}
/* Refuses new jobs and stops the store's threads.  Idempotent. */
static inline void job_store_stop(const job_store *js)
{
    if (js->ops)
        js->ops->stop(js->impl);
}
/* Stops (if needed) and frees the store's implementation; the handle is
 * cleared.  Accepts a handle that was never set. */
static inline void job_store_destroy(job_store *js)
{
    if (js->ops)
        js->ops->destroy(js->impl);
    js->ops = NULL;
    js->impl = NULL;
}

#endif
