/* simulations.c - see simulations.h. */
#include "simulations.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/request_cost.h"
#include "model/invariant.h"
#include "base/clock.h"

#include "http/replies.h"
#include "http/request_body.h"
#include "http/response_gzip.h"
#include "submit.h"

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

void simulations_cancel_all(server *s)
{
    pthread_mutex_lock(&s->inflight_lock);
    for (request_state *rs = s->inflight; rs; rs = rs->next)
        atomic_store(&rs->cancel, 1);
    pthread_mutex_unlock(&s->inflight_lock);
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
    if (failed && atomic_load(&rs->cancel) && atomic_load(&rs->srv->shutting_down)) {
        /* stopped by the shutdown, not by the request: retry elsewhere */
        api_error_set(&err, 503, "shutting_down", NULL, "the server is shutting down; retry");
        rs->resp_header = "Retry-After";
        snprintf(rs->resp_header_value, sizeof rs->resp_header_value, "5");
    } else if (failed && atomic_load(&rs->cancel) && strcmp(err.code, "cancelled") == 0) {
        /* the solver stopped because the client hung up (conn_guard.h); nginx's 499.  A
         * client that only half-closed does read this */
        api_error_set(&err, 499, "client_closed", NULL, "the client closed the connection; the work was stopped");
    }
    if (failed) {
        api_response_free(&rs->resp);
        if (api_encode_error(&err, &rs->resp) != 0)
            rs->resp.status = 500; /* body stays NULL: MHD thread sends a bare 500 */
    }
    api_results_free(rs->results, API_MAX_MODELS);
    /* results, states and divergence are gone: only the response is held now */
    size_t solved = api_request_solve_bytes(&rs->req);
    if (solved > rs->reserved)
        solved = rs->reserved;
    budget_release(rs->srv->budget, solved);
    rs->reserved -= solved;
    response_gzip_apply(rs); /* here, not on MHD's thread */
    if (rs->resp.status == 503 && !rs->resp_header) {
        rs->resp_header = "Retry-After";
        snprintf(rs->resp_header_value, sizeof rs->resp_header_value, "%u", retry_after_s(rs));
    }
    inflight_unlink(rs->srv, rs);
    complete_async(rs);
}

/* Model i of rs within what is left of the request's deadline.  Returns
 * the model's rc with rs->errs[i] filled on failure. */
static int run_model_in_time(request_state *rs, int i)
{
    const double now = clock_mono_s();
    const int first = atomic_fetch_add(&rs->started, 1) == 0;
    if (rs->deadline > 0 && now >= rs->deadline) {
        if (first)
            api_error_set(&rs->errs[i], 503, "busy", NULL,
                          "waited %.1f s in the queue, past the request's deadline of %g s; retry later",
                          now - rs->t0, rs->srv->cfg.limits.deadline_s);
        else
            api_error_set(&rs->errs[i], 504, "deadline_exceeded", NULL,
                          "the request's deadline of %g s passed before model %s started",
                          rs->srv->cfg.limits.deadline_s, dyn_model_name(rs->req.models[i]));
        return -ETIMEDOUT;
    }
    /* a shallow copy: each model gets the time left, the rest is shared read-only */
    api_request mine = rs->req;
    if (rs->deadline > 0)
        mine.sim.solver.max_wall_s = rs->deadline - now;
    return api_run_model(&mine, i, &rs->results[i], &rs->errs[i]);
}

static void job_work(pool_item *item)
{
    job *j = (job *)item;
    request_state *rs = j->rs;
    const int i = j->index;
    if (item->reserved)
        rs->reserved = item->reserved; /* only the batch's first item carries it */
    const double t0 = clock_mono_s();
    rs->rc[i] = run_model_in_time(rs, i);
    /* a failed model's results are empty: its wall time is measured here,
     * so a run cut by the deadline counts as the time it took */
    const double wall = rs->rc[i] == 0 ? rs->results[i].stats.wall_seconds : clock_mono_s() - t0;
    metrics_observe_simulation(wall, rs->results[i].stats.steps);
    int before = atomic_fetch_sub_explicit(&rs->pending, 1, memory_order_acq_rel);
    MS_INVARIANT(before >= 1); /* one decrement per model started */
    if (before == 1)
        finish_request(rs);
}

enum MHD_Result start_simulation(request_state *rs)
{
    server *s = rs->srv;
    api_error err;
    if (api_request_decode(rs->body ? rs->body : "", rs->len, rs->kind, &s->cfg.limits, &rs->req,
                           &err) != 0) {
        rs->decoded = 1;
        return send_api_error(rs, &err);
    }
    rs->decoded = 1;
    body_release(rs); /* not needed any more: bound memory per request */
    if (atomic_load(&s->shutting_down))
        return send_error(rs, 503, "shutting_down", "the server is shutting down", "Retry-After", "5");
    rs->req.sim.solver.cancel = &rs->cancel;
    rs->cost = api_request_cost_bytes(&rs->req);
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
