/* sweep_endpoints.c - see sweep_endpoints.h. */
#include "sweep_endpoints.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "http/replies.h"
#include "http/request_body.h"
#include "http/response_gzip.h"
#include "jobs/job_id.h"
#include "submit.h"

/* A POST sweep's own state (request_state.part): its decode on a worker. */
struct sweep_request {
    request_work work;
    int prefer_async; /* sent with Prefer: respond-async */
};

/* With a store whose results are work (--redis): the job whose result a
 * worker rebuilds (request_state.part). */
struct job_result_request {
    request_work work;
    char job_id[SWEEP_JOB_ID_LEN + 1];
};

/* Runs on the sweep dispatcher thread when a synchronous sweep finished. */
static void on_sweep_done(void *ctx, int status, char *body, size_t len, unsigned retry_after_s)
{
    request_state *rs = ctx;
    rs->resp.status = status;
    rs->resp.content_type = "application/json";
    rs->resp.body = body;
    rs->resp.len = len;
    response_gzip_apply(rs); /* on the dispatcher thread, not MHD's */
    if (status == 503) {
        rs->resp_header = "Retry-After";
        snprintf(rs->resp_header_value, sizeof rs->resp_header_value, "%u",
                 retry_after_s ? retry_after_s : 5);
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
    request_state *rs = ((request_work *)item)->rs;
    const struct sweep_request *sr = rs->part;
    server *s = rs->srv;
    api_error err;
    sweep sw;
    int rc = sweep_decode(rs->body ? rs->body : "", rs->len, &s->cfg.limits, s->cfg.max_sweep_points, &sw, &err);
    body_release(rs);
    budget_release(s->budget, item->reserved); /* the decode's peak is over; the sweep is the store's */
    if (rc == 0 && !budget_could_fit(s->budget, sweep_point_cost_bytes(&sw, 0))) {
        api_error_set(&err, 503, "over_budget", NULL,
                      "a point of this sweep needs %zu MB, more than the server's memory budget of %zu MB; "
                      "ask for fewer samples", sweep_point_cost_bytes(&sw, 0) >> 20, budget_limit(s->budget) >> 20);
        sweep_free(&sw);
        rc = -E2BIG;
    }
    if (rc != 0) {
        set_error_resp(rs, &err, NULL);
        complete_async(rs);
        return;
    }
    char id[SWEEP_JOB_ID_LEN + 1], token[SWEEP_JOB_ID_LEN + 1];
    const int async = sr->prefer_async || sw.points > s->cfg.sweep_sync_points;
    rc = async ? job_store_submit(&s->jobs, &sw, rs->client.text, rs->t0, id, token)
               : sweep_jobs_submit(s->sweeps, &sw, rs->client.text, rs->t0, on_sweep_done, rs, &rs->cancel, NULL);
    if (rc != 0) {
        sweep_free(&sw);
        if (rc == -EPIPE)
            api_error_set(&err, 503, "shutting_down", NULL, "the server is shutting down");
        else if (rc == -EDQUOT)
            api_error_set(&err, 503, "too_many_sweeps", NULL,
                          "this client has %u sweeps queued or running already; retry when one is done",
                          s->cfg.client_sweeps);
        else if (rc == -ENOTCONN)
            api_error_set(&err, 503, "queue_unavailable", NULL,
                          "the job queue (Redis) cannot be reached; retry shortly");
        else if (rc == -EAGAIN)
            api_error_set(&err, 503, "too_many_sweeps", NULL,
                          "the server runs as many sweeps (or keeps as many unfinished jobs) as it may; retry later");
        else
            api_error_set(&err, 500, "internal", NULL, "cannot start the sweep");
        if (err.status == 503)
            metrics_count_rejected();
        char retry[16];
        snprintf(retry, sizeof retry, "%u", rc == -EPIPE ? 5 : rc == -ENOTCONN ? 2 : retry_after_s(rs));
        set_error_resp(rs, &err, err.status == 503 ? retry : NULL);
        complete_async(rs);
        return;
    }
    if (!async)
        return; /* on_sweep_done completes the request */
    sweep_job_info info;
    outbuf b;
    outbuf_init(&b, 0);
    if (job_store_info(&s->jobs, id, &info) == 0) {
        memcpy(info.token, token, sizeof info.token); /* given out once, here */
        sweep_job_info_write_json(&b, &info);
    } else { /* expired already: cannot happen with ttl >= 1 s, but say so */
        outbuf_printf(&b, "{\"id\":\"%s\",\"token\":\"%s\"}", id, token);
    }
    rs->resp.status = 202;
    rs->resp.content_type = "application/json";
    rs->resp.body = outbuf_steal(&b, &rs->resp.len);
    rs->resp_header = MHD_HTTP_HEADER_LOCATION;
    snprintf(rs->resp_header_value, sizeof rs->resp_header_value, "/api/v1/jobs/%s", id);
    complete_async(rs);
}

/* One pool item w for rs running `work`; suspends rs, or answers the
 * refusal. */
static enum MHD_Result submit_one(request_state *rs, request_work *w, void (*work)(pool_item *))
{
    *w = (request_work){.item.work = work, .rs = rs};
    pool_item *item = &w->item;
    int rc = submit_and_suspend(rs, &item, 1);
    return rc != 0 ? refuse_full(rs, rc) : MHD_YES;
}

/* Attaches a part of `size` bytes to rs, freed with it; NULL when out of memory. */
static void *attach_part(request_state *rs, size_t size)
{
    rs->part = calloc(1, size);
    if (rs->part)
        rs->free_part = free;
    return rs->part;
}

static enum MHD_Result out_of_memory(request_state *rs)
{
    return send_error(rs, 503, "busy", "the server is out of memory; retry", "Retry-After", "2");
}

enum MHD_Result start_sweep(request_state *rs)
{
    server *s = rs->srv;
    rs->work_started = 1;
    if (atomic_load(&s->shutting_down))
        return send_error(rs, 503, "shutting_down", "the server is shutting down", "Retry-After", "5");
    struct sweep_request *sr = attach_part(rs, sizeof *sr);
    if (!sr)
        return out_of_memory(rs);
    sr->prefer_async = prefers_async(rs->conn);
    rs->cost = sweep_decode_cost_bytes(rs->len);
    return submit_one(rs, &sr->work, sweep_start_work);
}

/* --redis: Redis unreachable (503, retry) or a record that makes no sense (500). */
static enum MHD_Result queue_unavailable(request_state *rs, int rc)
{
    if (rc == -EIO)
        return send_error(rs, 500, "internal", "the job's record in Redis cannot be read", NULL, NULL);
    return send_error(rs, 503, "queue_unavailable", "the job queue (Redis) cannot be reached; retry shortly",
                      "Retry-After", "2");
}

/* Why a job's result cannot be given: rc from job_store_result (not 0). */
static void result_error(int rc, const sweep_job_info *info, const char *key, api_error *e)
{
    if (rc == -ENOENT)
        api_error_set(e, 404, "not_found", NULL, "no such job (unknown, expired or deleted)");
    else if (rc == -ENOMEM)
        api_error_set(e, 500, "internal", NULL, "out of memory");
    else if (rc == -EIO)
        api_error_set(e, 500, "internal", NULL, "the job's record in Redis cannot be read");
    else if (rc == -ENOTCONN)
        api_error_set(e, 503, "queue_unavailable", NULL, "the job queue (Redis) cannot be reached; retry shortly");
    else if (info->status == SWEEP_FAILED)
        api_error_set(e, 409, "job_failed", info->error.field, "the sweep failed: %s", info->error.message);
    else if (info->status == SWEEP_CANCELLED)
        api_error_set(e, 409, "cancelled", NULL, "the sweep was cancelled");
    else
        api_error_set(e, 409, "not_finished", NULL, "the sweep is %s (%.0f %% done); poll /api/v1/jobs/%s",
                      sweep_job_status_name(info->status), 100 * info->progress, key);
}

/*
 * On a worker, with --redis: the result is rebuilt from Redis, which means
 * decoding the job's spec (up to SWEEP_MAX_DECODE_BYTES of work) and
 * encoding its grid, then gzip'd when asked; on MHD's thread that would
 * hold every other client meanwhile.
 */
static void remote_result_work(pool_item *item)
{
    request_state *rs = ((request_work *)item)->rs;
    const struct job_result_request *jr = rs->part;
    sweep_job_info info = {0}; /* read only for -EBUSY, which fills it */
    char *body = NULL;
    size_t len = 0;
    int gzipped = 0;
    rs->reserved = item->reserved; /* released with the reply, or by on_completed */
    if (atomic_load(&rs->cancel)) { /* the client hung up while it waited (conn_guard.h) */
        api_error e;
        api_error_set(&e, 499, "client_closed", NULL, "the client closed the connection; the work was stopped");
        set_error_resp(rs, &e, NULL);
        complete_async(rs);
        return;
    }
    int rc = job_store_result(&rs->srv->jobs, jr->job_id, &info, 0, &body, &len, &gzipped);
    const size_t keep = rc == 0 && len < rs->reserved ? len : rc == 0 ? rs->reserved : 0;
    budget_release(rs->srv->budget, rs->reserved - keep); /* the decode is over: only the body is held */
    rs->reserved = keep;
    if (rc == 0) {
        rs->resp.status = 200;
        rs->resp.content_type = "application/json";
        rs->resp.body = body;
        rs->resp.len = len;
        response_gzip_apply(rs);
    } else {
        api_error e;
        result_error(rc, &info, jr->job_id, &e);
        set_error_resp(rs, &e, e.status == 503 ? "2" : NULL);
    }
    complete_async(rs);
}

/* A rebuild's cost before its record is read: the decode of the largest
 * spec a replica accepts and the largest grid's JSON; never more than the
 * whole budget (it could never start). */
static size_t rebuild_cost_bytes(const server *s)
{
    const size_t bound = sweep_decode_cost_bytes(s->cfg.max_body) + sweep_json_bound_bytes(s->cfg.max_sweep_points);
    const size_t limit = budget_limit(s->budget);
    return bound < limit ? bound : limit;
}

enum MHD_Result start_remote_result(request_state *rs)
{
    rs->work_started = 1;
    struct job_result_request *jr = rs->part;
    rs->cost = rebuild_cost_bytes(rs->srv);
    return submit_one(rs, &jr->work, remote_result_work);
}

static enum MHD_Result serve_result(request_state *rs, const char *key)
{
    server *s = rs->srv;
    response_gzip_wanted(rs);
    if (job_store_result_is_work(&s->jobs)) {
        /* not from this first callback: see start_remote_result */
        struct job_result_request *jr = attach_part(rs, sizeof *jr);
        if (!jr)
            return out_of_memory(rs);
        snprintf(jr->job_id, sizeof jr->job_id, "%s", key);
        rs->kind = REQ_JOB_RESULT;
        return MHD_YES;
    }
    sweep_job_info info = {0};
    char *body;
    size_t len;
    int rc = job_store_result(&s->jobs, key, &info, rs->gzip_ok, &body, &len, &rs->gzipped);
    if (rc == 0)
        return send_owned(rs, 200, "application/json", body, len, NULL, NULL);
    api_error e;
    result_error(rc, &info, key, &e);
    if (e.status == 503)
        return send_error(rs, 503, e.code, e.message, "Retry-After", "2");
    return send_api_error(rs, &e);
}

enum MHD_Result serve_job(request_state *rs, const char *id, const char *method)
{
    server *s = rs->srv;
    size_t n = strcspn(id, "/");
    const char *rest = id + n;
    const int result = strcmp(rest, "/result") == 0;
    if (!job_id_valid(id, n) || (*rest && !result))
        return send_error(rs, 404, "not_found", "no such job (ids are 32 hex digits)", NULL, NULL);
    char key[SWEEP_JOB_ID_LEN + 1];
    memcpy(key, id, n);
    key[n] = '\0';
    const int del = strcmp(method, MHD_HTTP_METHOD_DELETE) == 0;
    if (!is_get_or_head(method) && !(del && !result))
        return send_error(rs, 405, "method_not_allowed",
                          result ? "a job's result takes GET or HEAD" : "a job takes GET, HEAD or DELETE",
                          MHD_HTTP_HEADER_ALLOW, result ? "GET, HEAD" : "GET, HEAD, DELETE");
    if (result)
        return serve_result(rs, key);
    sweep_job_info info;
    const char *token = del ? MHD_lookup_connection_value(rs->conn, MHD_HEADER_KIND, "X-Job-Token") : NULL;
    int rc = del ? job_store_cancel(&s->jobs, key, rs->client.text, token, &info) : job_store_info(&s->jobs, key, &info);
    if (rc == -ENOENT)
        return send_error(rs, 404, "not_found", "no such job (unknown, expired or deleted)", NULL, NULL);
    if (rc == -EPERM)
        return send_error(rs, 403, "forbidden",
                          "only the client that submitted this job, or a request with its X-Job-Token, may delete it",
                          NULL, NULL);
    if (rc == -ENOTCONN || rc == -EIO)
        return queue_unavailable(rs, rc);
    if (rc == 1) /* a finished job, now forgotten */
        return send_owned(rs, 204, "application/json", NULL, 0, NULL, NULL);
    outbuf b;
    outbuf_init(&b, 0);
    sweep_job_info_write_json(&b, &info);
    return send_buf(rs, 200, "application/json", &b, NULL, NULL);
}

