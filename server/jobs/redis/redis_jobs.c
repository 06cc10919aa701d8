/* redis_jobs.c - the Redis job store itself: its sizes, creation, stop and
 * destruction, its metrics and its job_store face.  See redis_jobs.h; the
 * client's requests are redis_requests.c, the dispatcher thread
 * redis_dispatch.c. */
#include "redis_jobs_internal.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/random.h>
#include <unistd.h>

#include "base/clock.h"

void redis_jobs_write_metrics(redis_jobs *r, outbuf *b)
{
    size_t in_pool;
    ms_mutex_lock(&r->lock);
    in_pool = r->in_pool;
    ms_mutex_unlock(&r->lock);
    outbuf_printf(b,
                  "# HELP mecanum_redis_up 1 while the connection to Redis works.\n"
                  "# TYPE mecanum_redis_up gauge\n"
                  "mecanum_redis_up{conn=\"dispatcher\"} %d\n"
                  "mecanum_redis_up{conn=\"requests\"} %d\n"
                  "mecanum_redis_up{conn=\"http\"} %d\n"
                  "# HELP mecanum_redis_reconnects_total Connections to Redis regained after a loss.\n"
                  "# TYPE mecanum_redis_reconnects_total counter\n"
                  "mecanum_redis_reconnects_total %lu\n"
                  "# HELP mecanum_redis_points_computed_total Job points this replica computed and wrote.\n"
                  "# TYPE mecanum_redis_points_computed_total counter\n"
                  "mecanum_redis_points_computed_total %lu\n"
                  "# HELP mecanum_redis_points_claimed_total Points taken over from an idle replica.\n"
                  "# TYPE mecanum_redis_points_claimed_total counter\n"
                  "mecanum_redis_points_claimed_total %lu\n"
                  "# HELP mecanum_redis_points_skipped_total Points dropped because their job had ended.\n"
                  "# TYPE mecanum_redis_points_skipped_total counter\n"
                  "mecanum_redis_points_skipped_total %lu\n"
                  "# HELP mecanum_redis_points_failed_total Points whose computation failed (each fails its job).\n"
                  "# TYPE mecanum_redis_points_failed_total counter\n"
                  "mecanum_redis_points_failed_total %lu\n"
                  "# HELP mecanum_redis_job_ends_seen_total Jobs this replica was working on, seen ending elsewhere (done, cancelled, failed, expired).\n"
                  "# TYPE mecanum_redis_job_ends_seen_total counter\n"
                  "mecanum_redis_job_ends_seen_total %lu\n"
                  "# HELP mecanum_redis_jobs_failed_total Jobs this replica ended as failed.\n"
                  "# TYPE mecanum_redis_jobs_failed_total counter\n"
                  "mecanum_redis_jobs_failed_total %lu\n"
                  "# HELP mecanum_redis_points_handed_back_total Points this replica gave back to the others when it stopped.\n"
                  "# TYPE mecanum_redis_points_handed_back_total counter\n"
                  "mecanum_redis_points_handed_back_total %lu\n"
                  "# HELP mecanum_redis_points_running Job points in this replica's pool.\n"
                  "# TYPE mecanum_redis_points_running gauge\n"
                  "mecanum_redis_points_running %zu\n",
                  atomic_load(&r->disp.up), atomic_load(&r->req.up), atomic_load(&r->http.up),
                  atomic_load(&r->disp.reconnects) + atomic_load(&r->req.reconnects) +
                      atomic_load(&r->http.reconnects),
                  atomic_load(&r->computed),
                  atomic_load(&r->claimed), atomic_load(&r->skipped), atomic_load(&r->failed_points),
                  atomic_load(&r->cancels_seen),
                  atomic_load(&r->failed_jobs), atomic_load(&r->handed_back), in_pool);
}

void redis_jobs_config_sizes(redis_jobs_config *cfg, unsigned workers, const char *served_by)
{
    cfg->batch = workers > 4 ? workers : 4;
    if (cfg->batch > REDIS_WRITE_MAX)
        cfg->batch = REDIS_WRITE_MAX;
    cfg->window = workers + cfg->batch;
    unsigned short tag = 0;
    if (getrandom(&tag, sizeof tag, 0) != (ssize_t)sizeof tag)
        tag = (unsigned short)clock_mono_s();
    snprintf(cfg->replica, sizeof cfg->replica, "%.100s-%ld-%04x", served_by, (long)getpid(), tag);
}

/* r's three locks and its condition variable: 0, or a pthread error with
 * none of them left initialised. */
static int sync_init(redis_jobs *r)
{
    int rc = ms_mutex_init(&r->lock, LOCK_LEAF, "redis jobs");
    if (rc != 0)
        return rc;
    rc = ms_mutex_init(&r->req_lock, LOCK_REDIS_REQUEST, "redis request");
    if (rc == 0) {
        rc = ms_mutex_init(&r->http_lock, LOCK_REDIS_REQUEST, "redis http");
        if (rc == 0) {
            rc = clock_cond_init(&r->wake);
            if (rc == 0)
                return 0;
            ms_mutex_destroy(&r->http_lock);
        }
        ms_mutex_destroy(&r->req_lock);
    }
    ms_mutex_destroy(&r->lock);
    return rc;
}

int redis_jobs_create(pool *workers, const redis_jobs_config *cfg, redis_jobs **out)
{
    *out = NULL;
    if (!workers || cfg->window == 0 || cfg->batch == 0 || cfg->claim_after_s <= 0)
        return -EINVAL;
    redis_jobs *r = calloc(1, sizeof *r);
    if (!r)
        return -ENOMEM;
    r->cfg = *cfg;
    r->workers = workers;
    int rc = redis_resolver_new(cfg->url.host, &r->resolver);
    if (rc != 0) {
        free(r);
        return rc;
    }
    redis_conn_init(&r->disp, &cfg->url, r->resolver, "dispatcher");
    redis_conn_init(&r->req, &cfg->url, r->resolver, "requests");
    redis_conn_init(&r->http, &cfg->url, r->resolver, "http");
    snprintf(r->submitted_seen, sizeof r->submitted_seen, "0-0");
    rc = sync_init(r);
    if (rc != 0) { /* nothing connected yet: the connections hold nothing */
        redis_resolver_free(r->resolver);
        free(r);
        return -rc;
    }
    redis_resolver_refresh(r->resolver, 0); /* the name's first lookup, off this thread */
    rc = pthread_create(&r->thread, NULL, redis_dispatch_main, r);
    if (rc != 0) {
        redis_jobs_destroy(r);
        return -rc;
    }
    r->thread_started = 1;
    *out = r;
    return 0;
}

void redis_jobs_stop(redis_jobs *r)
{
    if (!r)
        return;
    atomic_store(&r->stopping, 1);
    ms_mutex_lock(&r->lock);
    pthread_cond_signal(&r->wake);
    ms_mutex_unlock(&r->lock);
    if (r->thread_started)
        pthread_join(r->thread, NULL);
    r->thread_started = 0;
}

void redis_jobs_destroy(redis_jobs *r)
{
    if (!r)
        return;
    redis_jobs_stop(r);
    redis_conn_close(&r->disp);
    redis_conn_close(&r->req);
    redis_conn_close(&r->http);
    redis_resolver_free(r->resolver);
    free(r->order);
    pthread_cond_destroy(&r->wake);
    ms_mutex_destroy(&r->http_lock);
    ms_mutex_destroy(&r->req_lock);
    ms_mutex_destroy(&r->lock);
    free(r);
}

/* ---- the Redis store of job_store.h ---- */

static int store_submit(void *impl, sweep *s, const char *client, double arrived, char *id, char *token)
{
    int rc = redis_jobs_submit(impl, s, client, arrived, id, token);
    if (rc == 0)
        sweep_free(s); /* Redis has its spec: the replicas decode their own */
    return rc;
}
static int store_info(void *impl, const char *id, sweep_job_info *info)
{
    return redis_jobs_info(impl, id, info);
}
static int store_result(void *impl, const char *id, sweep_job_info *info, int gzip_ok, char **body,
                        size_t *len, int *gzipped)
{
    (void)gzip_ok; /* rebuilt at each call: the caller gzips it if it likes */
    *gzipped = 0;
    return redis_jobs_result(impl, id, info, body, len);
}
static int store_cancel(void *impl, const char *id, const char *client, const char *token, sweep_job_info *info)
{
    return redis_jobs_cancel(impl, id, client, token, info);
}
static void store_write_metrics(void *impl, outbuf *b)
{
    redis_jobs_write_metrics(impl, b);
}
static void store_stop(void *impl)
{
    redis_jobs_stop(impl);
}
static void store_destroy(void *impl)
{
    redis_jobs_destroy(impl);
}

static const job_store_ops redis_store_ops = {
    .name = "redis", .result_is_work = 1,
    .submit = store_submit, .info = store_info, .result = store_result, .cancel = store_cancel,
    .write_metrics = store_write_metrics, .stop = store_stop, .destroy = store_destroy,
};

void redis_jobs_store(redis_jobs *r, job_store *out)
{
    out->ops = &redis_store_ops;
    out->impl = r;
}
