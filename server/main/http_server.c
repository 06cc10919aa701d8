/* http_server.c - the server's lifecycle: start, the request-completed
 * callback, stop.  See server/README.md for the design and the shutdown steps. */
#include "http_server.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

/* Step 6 of the shutdown: responses already being sent get until grace_s
 * after the stop began, and at least this long after the work is done. */
#define SEND_FLOOR_S 1.0

#include "base/clock.h"
#include "endpoints/live_session.h"
#include "endpoints/process_metrics.h"
#include "http/replies.h"
#include "http/request_body.h"
#include "model/invariant.h"
#include "endpoints/routes.h"
#include "http/server_state.h"
#include "http/strict_http.h"
#include "endpoints/simulations.h"
#include "jobs/redis/redis_jobs.h"

static void on_completed(void *cls, struct MHD_Connection *conn, void **con_cls,
                         enum MHD_RequestTerminationCode toe)
{
    (void)conn, (void)toe;
    server *s = cls;
    request_state *rs = *con_cls;
    if (!rs)
        return;
    *con_cls = NULL;
    if (rs->status == 0 && atomic_load_explicit(&rs->done, memory_order_acquire))
        rs->status = rs->resp.status; /* its client hung up (conn_guard.h) before the reply was queued:
                                       * log the reply it would have had */
    metrics_count_request(rs->ep, rs->status);
    if (!s->cfg.quiet)
        fprintf(stderr, "%s %s %s %d %zu %.1fms\n", rs->client.text, rs->method, rs->path, rs->status, rs->bytes,
                (clock_mono_s() - rs->t0) * 1e3);
    reply_drop_deferred(rs);
    conn_track_request_done(rs->track); /* still alive: MHD notifies CLOSED after this */
    body_release(rs);
    if (rs->reserved) /* the last byte of the response is out (or never will be) */
        budget_release(s->budget, rs->reserved);
    api_response_free(&rs->resp);
    if (rs->free_part)
        rs->free_part(rs->part);
    free(rs->body);
    free(rs);
    int before = atomic_fetch_sub(&s->active, 1);
    MS_INVARIANT(before >= 1); /* one per request state allocated */
    if (before == 1 && atomic_load(&s->shutting_down)) {
        ms_mutex_lock(&s->done_lock); /* server_stop checks `active` under it: no lost wake-up */
        pthread_cond_broadcast(&s->done_cond);
        ms_mutex_unlock(&s->done_lock);
    }
}

/* libmicrohttpd 0.9.75 answers some requests itself (414 URI too long, 431
 * headers too large, 400 malformed) without calling us; the one trace is
 * this log line, whose first argument is the status. */
static const char library_reply_fmt[] = "Error processing request (HTTP response code is %u";

static void mhd_log(void *cls, const char *fmt, va_list ap)
{
    server *s = cls;
    if (strncmp(fmt, library_reply_fmt, sizeof library_reply_fmt - 1) == 0) {
        va_list copy;
        va_copy(copy, ap);
        metrics_count_library_reply(va_arg(copy, unsigned));
        va_end(copy);
    }
    if (s->cfg.quiet)
        return;
    fputs("libmicrohttpd: ", stderr);
    /* MHD's own format strings: trusted, but not literals here */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
    vfprintf(stderr, fmt, ap);
#pragma GCC diagnostic pop
}

/* The server's two locks and its condition variable: 0, or a pthread
 * error with none of them left initialised. */
static int sync_init(server *s)
{
    int rc = ms_mutex_init(&s->inflight_lock, LOCK_LEAF, "inflight");
    if (rc != 0)
        return rc;
    rc = ms_mutex_init(&s->done_lock, LOCK_LEAF, "requests done");
    if (rc == 0) {
        rc = clock_cond_init(&s->done_cond);
        if (rc == 0)
            return 0;
        ms_mutex_destroy(&s->done_lock);
    }
    ms_mutex_destroy(&s->inflight_lock);
    return rc;
}

/* The pool and the budget it admits against. */
static int start_workers(server *s)
{
    const server_config *cfg = &s->cfg;
    s->budget = budget_create(cfg->memory_budget);
    s->uploads = upload_share_create(cfg->memory_budget, cfg->max_body, cfg->max_connections);
    int rc = s->budget && s->uploads ? pool_create(cfg->workers, cfg->queue, &s->workers) : -ENOMEM;
    if (rc != 0) {
        fprintf(stderr, "mecanum-server: cannot start %u workers: %s\n", cfg->workers, strerror(-rc));
        return rc;
    }
    pool_attach_budget(s->workers, s->budget);
    pool_set_client_cap(s->workers, cfg->client_queue);
    pool_set_warm_cache(s->workers, cfg->warm_cache);
    pool_set_preempt(s->workers, cfg->preempt != 0);
    s->live = live_sessions_create(cfg->client_live_sessions, cfg->live_sessions);
    return s->live ? 0 : -ENOMEM;
}

/* --redis: the Redis job store, with the same limits as in-memory jobs. */
static int start_redis_store(server *s)
{
    const server_config *cfg = &s->cfg;
    redis_jobs_config rc_cfg = {
        .url = cfg->redis_url, .claim_after_s = cfg->redis_claim_after_s, .limits = cfg->limits,
        .max_points = cfg->max_sweep_points, .max_per_client = cfg->client_sweeps,
        .max_kept = cfg->max_jobs, .ttl_s = cfg->job_ttl_s, .deadline_s = cfg->job_deadline_s,
    };
    redis_jobs_config_sizes(&rc_cfg, cfg->workers, cfg->served_by);
    redis_jobs *r;
    int rc = redis_jobs_create(s->workers, &rc_cfg, &r);
    if (rc == 0)
        redis_jobs_store(r, &s->jobs);
    return rc;
}

/* The sweep engine, and the job store picked once here: the engine itself
 * (memory) or Redis. */
static int start_sweeps(server *s)
{
    const server_config *cfg = &s->cfg;
    /* window: every worker busy plus one point ready, so the pool never idles
     * between points while single requests wait behind at most that many */
    const sweep_jobs_config jc = {
        .window = cfg->workers + 1, .max_active = cfg->max_sweeps,
        .max_per_client = cfg->client_sweeps, .max_kept = cfg->max_jobs,
        .ttl_s = cfg->job_ttl_s, .sync_deadline_s = cfg->limits.deadline_s,
        .async_deadline_s = cfg->job_deadline_s, .keep_gzip = cfg->api_gzip != 0,
    };
    int rc = sweep_jobs_create(s->workers, &jc, &s->sweeps);
    if (rc == 0 && cfg->redis[0])
        rc = start_redis_store(s);
    else if (rc == 0)
        sweep_jobs_store(s->sweeps, &s->jobs);
    if (rc != 0)
        fprintf(stderr, "mecanum-server: cannot start the sweep dispatcher: %s\n", strerror(-rc));
    return rc;
}

static int start_guard(server *s)
{
    const server_config *cfg = &s->cfg;
    const conn_guard_config gc = {
        .header_timeout_s = cfg->header_timeout_s, .idle_timeout_s = cfg->connection_timeout_s,
        .min_rate = cfg->min_rate, .rate_window_s = cfg->rate_window_s,
        .per_address = cfg->per_ip_limit, .max_connections = cfg->max_connections,
        .proxies = &s->cfg.proxies,
    };
    int rc = conn_guard_create(&gc, &s->guard);
    if (rc != 0)
        fprintf(stderr, "mecanum-server: cannot start the connection watchdog: %s\n", strerror(-rc));
    return rc;
}

static int start_daemon(server *s)
{
    const server_config *cfg = &s->cfg;
    struct sockaddr_in addr = {.sin_family = AF_INET, .sin_port = htons((uint16_t)cfg->port)};
    if (inet_pton(AF_INET, cfg->bind, &addr.sin_addr) != 1) {
        fprintf(stderr, "mecanum-server: --bind '%s' is not an IPv4 address\n", cfg->bind);
        return -EINVAL;
    }
    unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_EPOLL | MHD_ALLOW_SUSPEND_RESUME |
                     MHD_USE_ERROR_LOG;
    s->daemon = MHD_start_daemon(
        flags, (uint16_t)cfg->port, NULL, NULL, on_request, s, MHD_OPTION_EXTERNAL_LOGGER, mhd_log,
        s, MHD_OPTION_SOCK_ADDR, &addr,
        MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)cfg->connection_timeout_s,
        MHD_OPTION_CONNECTION_LIMIT, (unsigned)cfg->max_connections,
        MHD_OPTION_NOTIFY_CONNECTION, conn_guard_notify, s->guard,
        MHD_OPTION_URI_LOG_CALLBACK, strict_http_uri_log, NULL,
        MHD_OPTION_NOTIFY_COMPLETED, on_completed, s, MHD_OPTION_END);
    if (!s->daemon) {
        fprintf(stderr, "mecanum-server: cannot listen on %s:%d\n", cfg->bind, cfg->port);
        return -EADDRINUSE;
    }
    const union MHD_DaemonInfo *info = MHD_get_daemon_info(s->daemon, MHD_DAEMON_INFO_BIND_PORT);
    s->port = info ? (int)info->port : cfg->port;
    return 0;
}

/* Frees what start made, in the reverse order; each part may be absent.
 * The daemon must be stopped (or never started). */
static void free_parts(server *s)
{
    conn_guard_destroy(s->guard); /* every connection is closed: no track left */
    job_store_destroy(&s->jobs);
    sweep_jobs_destroy(s->sweeps);
    pool_destroy(s->workers);
    live_sessions_destroy(s->live); /* every live request was answered */
    cached_doc_free(&s->openapi_doc);
    cached_doc_free(&s->presets_doc);
    pthread_cond_destroy(&s->done_cond);
    ms_mutex_destroy(&s->done_lock);
    size_t leaked = budget_destroy(s->budget); /* every request_state is gone */
    MS_INVARIANT(leaked == 0);
    upload_share_destroy(s->uploads);
    ms_mutex_destroy(&s->inflight_lock);
    free(s);
}

int server_start(const server_config *cfg, server **out)
{
    *out = NULL;
    server *s = calloc(1, sizeof *s);
    if (!s)
        return -ENOMEM;
    s->cfg = *cfg;
    int rc = sync_init(s);
    if (rc != 0) {
        fprintf(stderr, "mecanum-server: cannot create the server's locks: %s\n", strerror(rc));
        free(s);
        return -rc;
    }
    metrics_init();
    process_metrics_init();
    s->has_root = static_root_open(&s->root, cfg->static_dir) == 0;
    if (!s->has_root)
        fprintf(stderr, "mecanum-server: static directory '%s' not found; the page is not served\n",
                cfg->static_dir);
    else
        (void)static_gzip_warm(&s->root); /* before MHD's thread: it never compresses a file */
    rc = start_workers(s);
    if (rc == 0)
        rc = start_sweeps(s);
    if (rc == 0)
        rc = start_guard(s);
    if (rc == 0)
        rc = start_daemon(s);
    if (rc != 0) {
        free_parts(s);
        return rc;
    }
    *out = s;
    return 0;
}

int server_port(const server *s)
{
    return s->port;
}

/* Step 6: waits until no request state is alive (every response sent or
 * its connection gone) or `until` (monotonic seconds) passes. */
static void wait_requests_done(server *s, double until)
{
    struct timespec ts;
    const double left = until - clock_mono_s();
    clock_deadline_after_ms(&ts, left > 0 ? (long)(left * 1000) : 0);
    ms_mutex_lock(&s->done_lock);
    while (atomic_load(&s->active) > 0)
        if (ms_cond_timedwait(&s->done_cond, &s->done_lock, &ts) == ETIMEDOUT)
            break;
    ms_mutex_unlock(&s->done_lock);
}

/* The numbered steps are those of server/README.md, "Shutdown". */
void server_stop(server *s)
{
    if (!s)
        return;
    const double started = clock_mono_s();
    atomic_store(&s->shutting_down, 1);                    /* 1 */
    /* 2: MHD's thread may still touch the socket until MHD_stop_daemon
     * (MHD's documentation of MHD_quiesce_daemon), so it is only shut down
     * here, which refuses new connections, and closed in step 7. */
    MHD_socket listen_fd = MHD_quiesce_daemon(s->daemon);
    if (listen_fd != MHD_INVALID_SOCKET)
        (void)shutdown(listen_fd, SHUT_RDWR); /* best effort: close follows */
    pool_shutdown(s->workers);                             /* 3 */
    job_store_stop(&s->jobs);                              /* 4 */
    sweep_jobs_stop(s->sweeps);
    if (pool_wait_idle(s->workers, (long)(s->cfg.grace_s * 1000)) != 0) { /* 5 */
        simulations_cancel_all(s);
        pool_wait_idle(s->workers, -1);
    }
    const double now = clock_mono_s();                     /* 6 */
    const double grace_end = started + s->cfg.grace_s;
    wait_requests_done(s, grace_end > now + SEND_FLOOR_S ? grace_end : now + SEND_FLOOR_S);
    ms_mutex_lock(&s->inflight_lock);                 /* 7 */
    MS_INVARIANT(s->inflight == NULL);
    ms_mutex_unlock(&s->inflight_lock);
    MHD_stop_daemon(s->daemon);
    if (listen_fd != MHD_INVALID_SOCKET)
        close(listen_fd);
    free_parts(s);
}
