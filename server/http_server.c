/* http_server.c - see http_server.h for threads, lock rule and ownership. */
#include "http_server.h"

#include <arpa/inet.h>
#include <errno.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <time.h>
#include <unistd.h>

#include "../api/catalog.h"
#include "../api/handler.h"
#include "../api/response.h"
#include "clock.h"
#include "metrics.h"
#include "openapi_doc.h"
#include "pool.h"
#include "static_files.h"
#include "sweep_jobs.h"

/* Most bytes of an oversized body we read and drop before closing. */
#define DISCARD_LIMIT ((size_t)16 << 20)

struct server {
    server_config cfg;
    struct MHD_Daemon *daemon;
    pool *workers;
    sweep_jobs *sweeps;
    static_root root;
    int has_root;
    int port;
    atomic_int shutting_down;
    atomic_int active; /* request states alive */
    pthread_mutex_t inflight_lock;
    struct request_state *inflight; /* suspended requests */
};

typedef struct job {
    pool_item item; /* first: the pool hands us this pointer */
    struct request_state *rs;
    int index;
} job;

typedef struct request_state {
    server *srv;
    struct MHD_Connection *conn;
    metrics_endpoint ep;
    char method[16];
    char path[160];
    double t0;
    int status;
    size_t bytes;

    int is_post; /* simulate or compare: wants a body */
    api_kind kind;
    api_format format;
    char *body;
    size_t len, cap;
    int too_large;
    int prefer_async; /* sweep sent with Prefer: respond-async */
    size_t discarded; /* bytes read and dropped after too_large */

    api_request req;
    int decoded;
    sim_result results[API_MAX_MODELS];
    int rc[API_MAX_MODELS];
    api_error errs[API_MAX_MODELS];
    job jobs[API_MAX_MODELS];
    atomic_int pending;
    atomic_int cancel;
    atomic_int done;
    atomic_int gate; /* see start_simulation */
    api_response resp;
    const char *resp_header;  /* one extra header for resp, or NULL */
    char resp_header_value[64];
    struct request_state *next, *prev; /* inflight list */
} request_state;

/* ---- responses ---- */

static void add_common_headers(server *s, struct MHD_Response *r, const char *type)
{
    MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, type);
    MHD_add_response_header(r, "X-Served-By", s->cfg.served_by);
    MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
    if (s->cfg.cors_origin[0]) {
        MHD_add_response_header(r, "Access-Control-Allow-Origin", s->cfg.cors_origin);
        MHD_add_response_header(r, "Vary", "Origin");
    }
}

/* Queues `body` (len bytes, malloc'd; ownership passes here) with `status`. */
static enum MHD_Result send_owned(request_state *rs, int status, const char *type, char *body,
                                  size_t len, const char *extra_name, const char *extra_value)
{
    struct MHD_Response *r = MHD_create_response_from_buffer(len, body, MHD_RESPMEM_MUST_FREE);
    if (!r) {
        free(body);
        return MHD_NO;
    }
    add_common_headers(rs->srv, r, type);
    if (strncmp(rs->path, "/api/", 5) == 0 || strcmp(rs->path, "/metrics") == 0)
        MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    if (extra_name)
        MHD_add_response_header(r, extra_name, extra_value);
    rs->status = status;
    rs->bytes = len;
    enum MHD_Result ret = MHD_queue_response(rs->conn, (unsigned)status, r);
    MHD_destroy_response(r);
    return ret;
}

static enum MHD_Result send_buf(request_state *rs, int status, const char *type, outbuf *b,
                                const char *extra_name, const char *extra_value)
{
    size_t len = 0;
    char *body = outbuf_steal(b, &len);
    if (!body)
        return MHD_NO;
    return send_owned(rs, status, type, body, len, extra_name, extra_value);
}

static enum MHD_Result send_error(request_state *rs, int status, const char *code,
                                  const char *message, const char *extra_name,
                                  const char *extra_value)
{
    api_error e;
    api_error_set(&e, status, code, NULL, "%s", message);
    outbuf b;
    outbuf_init(&b, 0);
    api_error_write_json(&b, &e);
    return send_buf(rs, status, "application/json", &b, extra_name, extra_value);
}

static enum MHD_Result send_api_error(request_state *rs, const api_error *e)
{
    outbuf b;
    outbuf_init(&b, 0);
    api_error_write_json(&b, e);
    return send_buf(rs, e->status, "application/json", &b, NULL, NULL);
}

/* ---- routing ---- */

typedef enum route_kind {
    ROUTE_GET,     /* GET/HEAD, answered at once */
    ROUTE_POST,    /* POST with a JSON body */
    ROUTE_SUBTREE, /* path is a prefix ending in '/'; the handler checks methods */
} route_kind;

typedef struct route {
    const char *path;
    metrics_endpoint ep;
    route_kind kind;
} route;

static const route routes[] = {
    {"/api/v1/simulate", EP_SIMULATE, ROUTE_POST}, {"/api/v1/compare", EP_COMPARE, ROUTE_POST},
    {"/api/v1/sweep", EP_SWEEP, ROUTE_POST},       {"/api/v1/jobs/", EP_JOBS, ROUTE_SUBTREE},
    {"/api/v1/limits", EP_LIMITS, ROUTE_GET},      {"/api/v1/models", EP_MODELS, ROUTE_GET},
    {"/api/v1/presets", EP_PRESETS, ROUTE_GET},    {"/api/v1/openapi.json", EP_OPENAPI, ROUTE_GET},
    {"/healthz", EP_HEALTHZ, ROUTE_GET},           {"/readyz", EP_READYZ, ROUTE_GET},
    {"/metrics", EP_METRICS, ROUTE_GET},
};

static const route *find_route(const char *url)
{
    for (size_t i = 0; i < sizeof routes / sizeof routes[0]; i++) {
        const route *r = &routes[i];
        if (r->kind == ROUTE_SUBTREE ? strncmp(url, r->path, strlen(r->path)) == 0 : strcmp(url, r->path) == 0)
            return r;
    }
    return NULL;
}

static int is_get(const char *method)
{
    return strcmp(method, MHD_HTTP_METHOD_GET) == 0 || strcmp(method, MHD_HTTP_METHOD_HEAD) == 0;
}

static enum MHD_Result serve_static(request_state *rs, const char *url)
{
    server *s = rs->srv;
    static_file f;
    if (!s->has_root || static_open(&s->root, url, &f) != 0)
        return send_error(rs, 404, "not_found", "no such file", NULL, NULL);
    struct MHD_Response *r = MHD_create_response_from_fd((uint64_t)f.size, f.fd);
    if (!r) {
        close(f.fd);
        return MHD_NO;
    }
    add_common_headers(s, r, f.content_type);
    /* The page changes with each release; its assets are small: revalidate. */
    MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL,
                            f.is_html ? "no-cache" : "public, max-age=300");
    char lm[64];
    time_t mt = (time_t)f.mtime;
    struct tm tmv;
    strftime(lm, sizeof lm, "%a, %d %b %Y %H:%M:%S GMT", gmtime_r(&mt, &tmv));
    MHD_add_response_header(r, MHD_HTTP_HEADER_LAST_MODIFIED, lm);
    rs->status = 200;
    rs->bytes = (size_t)f.size;
    enum MHD_Result ret = MHD_queue_response(rs->conn, MHD_HTTP_OK, r);
    MHD_destroy_response(r);
    return ret;
}

static enum MHD_Result serve_get(request_state *rs, const route *rt)
{
    server *s = rs->srv;
    outbuf b;
    outbuf_init(&b, 0);
    switch (rt->ep) {
    case EP_MODELS:
        api_write_models(&b);
        return send_buf(rs, 200, "application/json", &b, NULL, NULL);
    case EP_PRESETS:
        api_write_presets(&b);
        return send_buf(rs, 200, "application/json", &b, NULL, NULL);
    case EP_OPENAPI:
        outbuf_append(&b, openapi_json, openapi_json_len);
        return send_buf(rs, 200, "application/json", &b, NULL, NULL);
    case EP_HEALTHZ:
        outbuf_puts(&b, "{\"status\":\"ok\"}");
        return send_buf(rs, 200, "application/json", &b, NULL, NULL);
    case EP_READYZ:
        if (atomic_load(&s->shutting_down)) {
            outbuf_free(&b);
            return send_error(rs, 503, "shutting_down", "the server is shutting down", NULL, NULL);
        }
        outbuf_puts(&b, "{\"status\":\"ready\"}");
        return send_buf(rs, 200, "application/json", &b, NULL, NULL);
    case EP_LIMITS: {
        const server_config *c = &s->cfg;
        outbuf_printf(&b,
                      "{\"max_body\":%zu,\"max_samples\":%zu,\"max_t_end\":%.17g,\"max_knots\":%zu,"
                      "\"max_steps\":%ld,\"deadline_s\":%.17g,\"workers\":%u,\"sweep_sync_points\":%zu,"
                      "\"max_sweep_points\":%zu,\"max_sweeps\":%u,\"max_jobs\":%u,\"job_ttl_s\":%.17g,"
                      "\"job_deadline_s\":%.17g}",
                      c->max_body, c->limits.max_samples, c->limits.max_t_end, c->limits.max_knots,
                      c->limits.max_steps, c->limits.deadline_s, c->workers, c->sweep_sync_points,
                      c->max_sweep_points, c->max_sweeps, c->max_jobs, c->job_ttl_s, c->job_deadline_s);
        return send_buf(rs, 200, "application/json", &b, NULL, NULL);
    }
    case EP_METRICS: {
        pool_stats st;
        pool_get_stats(s->workers, &st);
        metrics_write(&b, st.queued, st.busy, st.workers);
        size_t active, kept;
        sweep_jobs_counts(s->sweeps, &active, &kept);
        metrics_write_sweeps(&b, active, kept);
        return send_buf(rs, 200, "text/plain; version=0.0.4; charset=utf-8", &b, NULL, NULL);
    }
    default:
        outbuf_free(&b);
        return send_error(rs, 404, "not_found", "no such endpoint", NULL, NULL);
    }
}

/* ---- simulations ---- */

static void inflight_link(server *s, request_state *rs)
{
    pthread_mutex_lock(&s->inflight_lock);
    rs->prev = NULL;
    rs->next = s->inflight;
    if (s->inflight)
        s->inflight->prev = rs;
    s->inflight = rs;
    pthread_mutex_unlock(&s->inflight_lock);
}

static void inflight_unlink(server *s, request_state *rs)
{
    pthread_mutex_lock(&s->inflight_lock);
    if (rs->prev)
        rs->prev->next = rs->next;
    else
        s->inflight = rs->next;
    if (rs->next)
        rs->next->prev = rs->prev;
    rs->next = rs->prev = NULL;
    pthread_mutex_unlock(&s->inflight_lock);
}

/* On a worker (or the sweep dispatcher): hands the finished response (rs->resp) back to MHD's thread. */
static void complete_async(request_state *rs)
{
    struct MHD_Connection *conn = rs->conn;
    atomic_store_explicit(&rs->done, 1, memory_order_release);
    if (atomic_fetch_sub_explicit(&rs->gate, 1, memory_order_acq_rel) == 1)
        MHD_resume_connection(conn); /* rs is MHD's thread's again: not touched after */
}

/* Runs on the worker that completed the request's last model. */
static void finish_request(request_state *rs)
{
    api_error err;
    int failed = 0;
    for (int i = 0; i < rs->req.model_count && !failed; i++)
        if (rs->rc[i] != 0) {
            err = rs->errs[i];
            failed = 1;
        }
    if (!failed && api_encode(&rs->req, rs->results, rs->format, &rs->resp) != 0) {
        api_error_set(&err, 500, "internal", NULL, "out of memory while encoding the response");
        failed = 1;
    }
    if (failed) {
        api_response_free(&rs->resp);
        if (api_encode_error(&err, &rs->resp) != 0)
            rs->resp.status = 500; /* body stays NULL: MHD thread sends a bare 500 */
    }
    api_results_free(rs->results, API_MAX_MODELS);
    inflight_unlink(rs->srv, rs);
    complete_async(rs);
}

static void job_work(pool_item *item)
{
    job *j = (job *)item;
    request_state *rs = j->rs;
    const int i = j->index;
    rs->rc[i] = api_run_model(&rs->req, i, &rs->results[i], &rs->errs[i]);
    metrics_observe_simulation(rs->results[i].stats.wall_seconds, rs->results[i].stats.steps);
    if (atomic_fetch_sub_explicit(&rs->pending, 1, memory_order_acq_rel) == 1)
        finish_request(rs);
}

static int wants_csv(struct MHD_Connection *conn)
{
    const char *f = MHD_lookup_connection_value(conn, MHD_GET_ARGUMENT_KIND, "format");
    if (f)
        return strcmp(f, "csv") == 0;
    const char *accept = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_ACCEPT);
    return accept && strstr(accept, "text/csv") != NULL;
}

/*
 * Queues items (all or none) and suspends rs's connection.  Two parties must
 * be past their step before the connection is resumed: this thread
 * (suspended it) and whoever completes the request (complete_async, once
 * the response is ready).  Whoever arrives second resumes, so a fast worker
 * can never resume a connection that is not suspended yet.  Returns 0, or
 * the pool's error with nothing queued and the connection not suspended.
 */
static int submit_and_suspend(request_state *rs, pool_item **items, size_t n)
{
    atomic_store(&rs->gate, 2);
    int rc = pool_submit_batch(rs->srv->workers, items, n);
    if (rc != 0)
        return rc;
    struct MHD_Connection *conn = rs->conn;
    MHD_suspend_connection(conn);
    if (atomic_fetch_sub_explicit(&rs->gate, 1, memory_order_acq_rel) == 1)
        MHD_resume_connection(conn);
    return 0;
}

/* The 503 for a refused submit_and_suspend. */
static enum MHD_Result refuse_full(request_state *rs, int rc)
{
    metrics_count_rejected();
    return send_error(rs, 503, rc == -EPIPE ? "shutting_down" : "busy",
                      rc == -EPIPE ? "the server is shutting down"
                                   : "all workers are busy and the queue is full; retry shortly",
                      "Retry-After", "1");
}

static enum MHD_Result start_simulation(request_state *rs)
{
    server *s = rs->srv;
    api_error err;
    if (api_request_decode(rs->body ? rs->body : "", rs->len, rs->kind, &s->cfg.limits, &rs->req,
                           &err) != 0) {
        rs->decoded = 1;
        return send_api_error(rs, &err);
    }
    rs->decoded = 1;
    free(rs->body); /* not needed any more: bound memory per request */
    rs->body = NULL;
    rs->cap = 0;
    if (atomic_load(&s->shutting_down))
        return send_error(rs, 503, "shutting_down", "the server is shutting down", "Retry-After", "5");
    rs->req.sim.solver.cancel = &rs->cancel;
    const int n = rs->req.model_count;
    pool_item *items[API_MAX_MODELS];
    for (int i = 0; i < n; i++) {
        rs->jobs[i].item.work = job_work;
        rs->jobs[i].rs = rs;
        rs->jobs[i].index = i;
        items[i] = &rs->jobs[i].item;
    }
    atomic_store(&rs->pending, n);
    inflight_link(s, rs);
    int rc = submit_and_suspend(rs, items, (size_t)n);
    if (rc != 0) {
        inflight_unlink(s, rs);
        return refuse_full(rs, rc);
    }
    return MHD_YES;
}

/* ---- sweeps ---- */

/* Runs on the sweep dispatcher thread when a synchronous sweep finished. */
static void on_sweep_done(void *ctx, int status, char *body, size_t len)
{
    request_state *rs = ctx;
    rs->resp.status = status;
    rs->resp.content_type = "application/json";
    rs->resp.body = body;
    rs->resp.len = len;
    if (status == 503) {
        rs->resp_header = "Retry-After";
        snprintf(rs->resp_header_value, sizeof rs->resp_header_value, "5");
    }
    complete_async(rs);
}

static int prefers_async(struct MHD_Connection *conn)
{
    const char *p = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "Prefer");
    for (; p && *p; p++)
        if (strncasecmp(p, "respond-async", 13) == 0)
            return 1;
    return 0;
}

static void set_error_resp(request_state *rs, const api_error *e, const char *retry_after)
{
    api_response_free(&rs->resp);
    if (api_encode_error(e, &rs->resp) != 0)
        rs->resp.status = 500;
    if (retry_after) {
        rs->resp_header = "Retry-After";
        snprintf(rs->resp_header_value, sizeof rs->resp_header_value, "%s", retry_after);
    }
}

/*
 * On a worker (decoding a sweep validates the base once per axis value:
 * up to SWEEP_MAX_DECODE_BYTES of work, too much for MHD's thread).  Sweeps
 * up to sweep_sync_points points (without Prefer: respond-async) go on to
 * run for this connection; larger ones become jobs answered 202 + Location.
 */
static void sweep_start_work(pool_item *item)
{
    job *j = (job *)item;
    request_state *rs = j->rs;
    server *s = rs->srv;
    api_error err;
    sweep sw;
    int rc = sweep_decode(rs->body ? rs->body : "", rs->len, &s->cfg.limits, s->cfg.max_sweep_points, &sw, &err);
    free(rs->body);
    rs->body = NULL;
    rs->cap = 0;
    if (rc != 0) {
        set_error_resp(rs, &err, NULL);
        complete_async(rs);
        return;
    }
    char id[SWEEP_JOB_ID_LEN + 1];
    const int async = rs->prefer_async || sw.points > s->cfg.sweep_sync_points;
    rc = sweep_jobs_submit(s->sweeps, &sw, async ? NULL : on_sweep_done, rs, id);
    if (rc != 0) {
        sweep_free(&sw);
        metrics_count_rejected();
        if (rc == -EPIPE)
            api_error_set(&err, 503, "shutting_down", NULL, "the server is shutting down");
        else if (rc == -EAGAIN)
            api_error_set(&err, 503, "too_many_sweeps", NULL,
                          "the server runs as many sweeps (or keeps as many jobs) as it may; retry later");
        else
            api_error_set(&err, 500, "internal", NULL, "cannot start the sweep");
        set_error_resp(rs, &err, rc == -EPIPE ? "5" : rc == -EAGAIN ? "2" : NULL);
        complete_async(rs);
        return;
    }
    if (!async)
        return; /* on_sweep_done completes the request */
    sweep_job_info info;
    outbuf b;
    outbuf_init(&b, 0);
    if (sweep_jobs_info(s->sweeps, id, &info) == 0)
        sweep_job_info_write_json(&b, &info);
    else /* expired already: cannot happen with ttl >= 1 s, but say so */
        outbuf_printf(&b, "{\"id\":\"%s\"}", id);
    rs->resp.status = 202;
    rs->resp.content_type = "application/json";
    rs->resp.body = outbuf_steal(&b, &rs->resp.len);
    rs->resp_header = MHD_HTTP_HEADER_LOCATION;
    snprintf(rs->resp_header_value, sizeof rs->resp_header_value, "/api/v1/jobs/%s", id);
    complete_async(rs);
}

static enum MHD_Result start_sweep(request_state *rs)
{
    server *s = rs->srv;
    rs->decoded = 1;
    if (atomic_load(&s->shutting_down))
        return send_error(rs, 503, "shutting_down", "the server is shutting down", "Retry-After", "5");
    rs->prefer_async = prefers_async(rs->conn);
    rs->jobs[0].item.work = sweep_start_work;
    rs->jobs[0].rs = rs;
    rs->jobs[0].index = 0;
    pool_item *item = &rs->jobs[0].item;
    int rc = submit_and_suspend(rs, &item, 1);
    return rc != 0 ? refuse_full(rs, rc) : MHD_YES;
}

static int is_job_id(const char *p, size_t n)
{
    if (n != SWEEP_JOB_ID_LEN)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (!((p[i] >= '0' && p[i] <= '9') || (p[i] >= 'a' && p[i] <= 'f')))
            return 0;
    return 1;
}

/* GET|DELETE /api/v1/jobs/{id}, GET /api/v1/jobs/{id}/result; `id` is the
 * URL after the route's prefix. */
static enum MHD_Result serve_job(request_state *rs, const char *id, const char *method)
{
    server *s = rs->srv;
    size_t n = strcspn(id, "/");
    const char *rest = id + n;
    const int result = strcmp(rest, "/result") == 0;
    if (!is_job_id(id, n) || (*rest && !result))
        return send_error(rs, 404, "not_found", "no such job (ids are 32 hex digits)", NULL, NULL);
    char key[SWEEP_JOB_ID_LEN + 1];
    memcpy(key, id, n);
    key[n] = '\0';
    const int del = strcmp(method, MHD_HTTP_METHOD_DELETE) == 0;
    if (!is_get(method) && !(del && !result))
        return send_error(rs, 405, "method_not_allowed",
                          result ? "a job's result takes GET or HEAD" : "a job takes GET, HEAD or DELETE",
                          MHD_HTTP_HEADER_ALLOW, result ? "GET, HEAD" : "GET, HEAD, DELETE");
    sweep_job_info info;
    if (result) {
        char *body;
        size_t len;
        int rc = sweep_jobs_result(s->sweeps, key, &info, &body, &len);
        if (rc == 0)
            return send_owned(rs, 200, "application/json", body, len, NULL, NULL);
        if (rc == -ENOENT)
            return send_error(rs, 404, "not_found", "no such job (unknown, expired or deleted)", NULL, NULL);
        if (rc == -ENOMEM)
            return send_error(rs, 500, "internal", "out of memory", NULL, NULL);
        api_error e;
        if (info.status == SWEEP_FAILED)
            api_error_set(&e, 409, "job_failed", info.error.field, "the sweep failed: %s", info.error.message);
        else if (info.status == SWEEP_CANCELLED)
            api_error_set(&e, 409, "cancelled", NULL, "the sweep was cancelled");
        else
            api_error_set(&e, 409, "not_finished", NULL, "the sweep is %s (%.0f %% done); poll /api/v1/jobs/%s",
                          sweep_job_status_name(info.status), 100 * info.progress, key);
        return send_api_error(rs, &e);
    }
    int rc = del ? sweep_jobs_cancel(s->sweeps, key, &info) : sweep_jobs_info(s->sweeps, key, &info);
    if (rc == -ENOENT)
        return send_error(rs, 404, "not_found", "no such job (unknown, expired or deleted)", NULL, NULL);
    if (rc == 1) /* a finished job, now forgotten */
        return send_owned(rs, 204, "application/json", NULL, 0, NULL, NULL);
    outbuf b;
    outbuf_init(&b, 0);
    sweep_job_info_write_json(&b, &info);
    return send_buf(rs, 200, "application/json", &b, NULL, NULL);
}

static enum MHD_Result deliver(request_state *rs)
{
    if (!rs->resp.body)
        return send_error(rs, 500, "internal", "out of memory", NULL, NULL);
    char *body = rs->resp.body;
    rs->resp.body = NULL;
    return send_owned(rs, rs->resp.status, rs->resp.content_type, body, rs->resp.len, rs->resp_header,
                      rs->resp_header ? rs->resp_header_value : NULL);
}

static int content_type_ok(struct MHD_Connection *conn)
{
    const char *ct = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_TYPE);
    if (!ct)
        return 1;
    size_t n = strcspn(ct, ";");
    while (n > 0 && (ct[n - 1] == ' ' || ct[n - 1] == '\t'))
        n--;
    return n == strlen("application/json") && strncasecmp(ct, "application/json", n) == 0;
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *conn, const char *url,
                                  const char *method, const char *version,
                                  const char *upload_data, size_t *upload_size, void **con_cls)
{
    (void)version;
    server *s = cls;
    request_state *rs = *con_cls;
    if (!rs) {
        rs = calloc(1, sizeof *rs);
        if (!rs)
            return MHD_NO;
        atomic_fetch_add(&s->active, 1);
        rs->srv = s;
        rs->conn = conn;
        rs->t0 = clock_mono_s();
        snprintf(rs->method, sizeof rs->method, "%s", method);
        snprintf(rs->path, sizeof rs->path, "%s", url);
        *con_cls = rs;

        const route *rt = find_route(url);
        rs->ep = rt ? rt->ep : (strncmp(url, "/api/", 5) == 0 ? EP_OTHER : EP_STATIC);
        if (s->cfg.cors_origin[0] && strcmp(method, MHD_HTTP_METHOD_OPTIONS) == 0) {
            rs->status = 204;
            struct MHD_Response *r = MHD_create_response_from_buffer(0, NULL, MHD_RESPMEM_PERSISTENT);
            if (!r)
                return MHD_NO;
            add_common_headers(s, r, "text/plain");
            MHD_add_response_header(r, "Access-Control-Allow-Methods", "GET, HEAD, POST, DELETE, OPTIONS");
            MHD_add_response_header(r, "Access-Control-Allow-Headers", "Content-Type, Accept, Prefer");
            MHD_add_response_header(r, "Access-Control-Expose-Headers", "Location, Retry-After, X-Served-By");
            MHD_add_response_header(r, "Access-Control-Max-Age", "600");
            enum MHD_Result ret = MHD_queue_response(conn, MHD_HTTP_NO_CONTENT, r);
            MHD_destroy_response(r);
            return ret;
        }
        if (!rt) {
            if (rs->ep == EP_OTHER)
                return send_error(rs, 404, "not_found", "no such endpoint", NULL, NULL);
            if (!is_get(method))
                return send_error(rs, 405, "method_not_allowed", "static files take GET or HEAD",
                                  MHD_HTTP_HEADER_ALLOW, "GET, HEAD");
            return serve_static(rs, url);
        }
        if (rt->kind == ROUTE_SUBTREE)
            return serve_job(rs, url + strlen(rt->path), method);
        if (rt->kind == ROUTE_GET) {
            if (!is_get(method))
                return send_error(rs, 405, "method_not_allowed", "this endpoint takes GET or HEAD",
                                  MHD_HTTP_HEADER_ALLOW, "GET, HEAD");
            return serve_get(rs, rt);
        }
        if (strcmp(method, MHD_HTTP_METHOD_POST) != 0)
            return send_error(rs, 405, "method_not_allowed", "this endpoint takes POST",
                              MHD_HTTP_HEADER_ALLOW, "POST");
        if (!content_type_ok(conn))
            return send_error(rs, 415, "unsupported_media_type",
                              "send the request as Content-Type: application/json", NULL, NULL);
        const char *cl = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_LENGTH);
        if (cl && strtoull(cl, NULL, 10) > s->cfg.max_body)
            return send_error(rs, 413, "body_too_large", "the request body is larger than the limit",
                              NULL, NULL);
        rs->is_post = 1;
        rs->kind = rt->ep == EP_SIMULATE ? API_SIMULATE : API_COMPARE;
        rs->format = wants_csv(conn) ? API_CSV : API_JSON;
        return MHD_YES; /* wait for the body */
    }

    if (atomic_load_explicit(&rs->done, memory_order_acquire))
        return deliver(rs);
    if (*upload_size) {
        size_t n = *upload_size;
        *upload_size = 0;
        if (rs->too_large || n > s->cfg.max_body - rs->len) {
            /* Over the limit: drop the body, keep reading (without storing)
             * so the client gets its 413 rather than a reset, but only up to
             * DISCARD_LIMIT bytes; past that, close the connection. */
            rs->too_large = 1;
            free(rs->body);
            rs->body = NULL;
            rs->cap = 0;
            rs->discarded += n;
            return rs->discarded > DISCARD_LIMIT ? MHD_NO : MHD_YES;
        }
        if (rs->len + n > rs->cap) {
            size_t cap = rs->cap ? rs->cap : 4096;
            while (cap < rs->len + n)
                cap *= 2;
            if (cap > s->cfg.max_body)
                cap = s->cfg.max_body;
            char *p = realloc(rs->body, cap);
            if (!p)
                return MHD_NO;
            rs->body = p;
            rs->cap = cap;
        }
        memcpy(rs->body + rs->len, upload_data, n);
        rs->len += n;
        return MHD_YES;
    }
    if (rs->too_large)
        return send_error(rs, 413, "body_too_large", "the request body is larger than the limit",
                          MHD_HTTP_HEADER_CONNECTION, "close");
    if (rs->is_post && !rs->decoded)
        return rs->ep == EP_SWEEP ? start_sweep(rs) : start_simulation(rs);
    return MHD_YES;
}

static void on_completed(void *cls, struct MHD_Connection *conn, void **con_cls,
                         enum MHD_RequestTerminationCode toe)
{
    (void)conn, (void)toe;
    server *s = cls;
    request_state *rs = *con_cls;
    if (!rs)
        return;
    *con_cls = NULL;
    metrics_count_request(rs->ep, rs->status);
    if (!s->cfg.quiet)
        fprintf(stderr, "%s %s %d %zu %.1fms\n", rs->method, rs->path, rs->status, rs->bytes,
                (clock_mono_s() - rs->t0) * 1e3);
    api_response_free(&rs->resp);
    api_request_free(&rs->req);
    api_results_free(rs->results, API_MAX_MODELS);
    free(rs->body);
    free(rs);
    atomic_fetch_sub(&s->active, 1);
}

static void mhd_log(void *cls, const char *fmt, va_list ap)
{
    server *s = cls;
    if (s->cfg.quiet)
        return;
    fputs("libmicrohttpd: ", stderr);
    /* MHD's own format strings: trusted, but not literals here */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
    vfprintf(stderr, fmt, ap);
#pragma GCC diagnostic pop
}

int server_start(const server_config *cfg, server **out)
{
    *out = NULL;
    server *s = calloc(1, sizeof *s);
    if (!s)
        return -ENOMEM;
    s->cfg = *cfg;
    pthread_mutex_init(&s->inflight_lock, NULL);
    metrics_init();
    int rc = static_root_open(&s->root, cfg->static_dir);
    s->has_root = rc == 0;
    if (rc != 0)
        fprintf(stderr, "mecanum-server: static directory '%s' not found; the page is not served\n",
                cfg->static_dir);
    rc = pool_create(cfg->workers, cfg->queue, &s->workers);
    if (rc != 0) {
        fprintf(stderr, "mecanum-server: cannot start %u workers: %s\n", cfg->workers, strerror(-rc));
        goto fail;
    }
    /* window: every worker busy plus one point ready, so the pool never idles
     * between points while single requests wait behind at most that many */
    const sweep_jobs_config jc = {
        .window = cfg->workers + 1, .max_active = cfg->max_sweeps, .max_kept = cfg->max_jobs,
        .ttl_s = cfg->job_ttl_s, .sync_deadline_s = cfg->limits.deadline_s,
        .async_deadline_s = cfg->job_deadline_s,
    };
    rc = sweep_jobs_create(s->workers, &jc, &s->sweeps);
    if (rc != 0) {
        fprintf(stderr, "mecanum-server: cannot start the sweep dispatcher: %s\n", strerror(-rc));
        goto fail;
    }
    struct sockaddr_in addr = {.sin_family = AF_INET, .sin_port = htons((uint16_t)cfg->port)};
    if (inet_pton(AF_INET, cfg->bind, &addr.sin_addr) != 1) {
        fprintf(stderr, "mecanum-server: --bind '%s' is not an IPv4 address\n", cfg->bind);
        rc = -EINVAL;
        goto fail;
    }
    unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_EPOLL | MHD_ALLOW_SUSPEND_RESUME |
                     MHD_USE_ERROR_LOG;
    s->daemon = MHD_start_daemon(
        flags, (uint16_t)cfg->port, NULL, NULL, on_request, s, MHD_OPTION_EXTERNAL_LOGGER, mhd_log,
        s, MHD_OPTION_SOCK_ADDR, &addr,
        MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)cfg->connection_timeout_s,
        MHD_OPTION_CONNECTION_LIMIT, (unsigned)cfg->max_connections,
        MHD_OPTION_PER_IP_CONNECTION_LIMIT, (unsigned)cfg->per_ip_limit,
        MHD_OPTION_NOTIFY_COMPLETED, on_completed, s, MHD_OPTION_END);
    if (!s->daemon) {
        fprintf(stderr, "mecanum-server: cannot listen on %s:%d\n", cfg->bind, cfg->port);
        rc = -EADDRINUSE;
        goto fail;
    }
    const union MHD_DaemonInfo *info = MHD_get_daemon_info(s->daemon, MHD_DAEMON_INFO_BIND_PORT);
    s->port = info ? (int)info->port : cfg->port;
    *out = s;
    return 0;
fail:
    sweep_jobs_destroy(s->sweeps);
    pool_destroy(s->workers);
    pthread_mutex_destroy(&s->inflight_lock);
    free(s);
    return rc;
}

int server_port(const server *s)
{
    return s->port;
}

void server_stop(server *s)
{
    if (!s)
        return;
    atomic_store(&s->shutting_down, 1);
    MHD_socket listen_fd = MHD_quiesce_daemon(s->daemon);
    if (listen_fd != MHD_INVALID_SOCKET)
        close(listen_fd);
    /* Sweeps are cancelled at once (waiting sweep clients get 503 and may
     * retry on another replica; jobs are lost on restart anyway). */
    sweep_jobs_stop(s->sweeps);
    if (pool_wait_idle(s->workers, (long)(s->cfg.grace_s * 1000)) != 0) {
        pthread_mutex_lock(&s->inflight_lock);
        for (request_state *rs = s->inflight; rs; rs = rs->next)
            atomic_store(&rs->cancel, 1);
        pthread_mutex_unlock(&s->inflight_lock);
        pool_wait_idle(s->workers, -1);
    }
    /* Every suspended connection has been resumed by its worker; give MHD a
     * moment to send those responses. */
    for (int i = 0; i < 200 && atomic_load(&s->active) > 0; i++)
        usleep(10000);
    MHD_stop_daemon(s->daemon);
    sweep_jobs_destroy(s->sweeps);
    pool_destroy(s->workers);
    pthread_mutex_destroy(&s->inflight_lock);
    free(s);
}
