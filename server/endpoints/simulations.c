/* simulations.c - see simulations.h. */
#include "simulations.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/characterize_api.h"
#include "api/request_cost.h"
#include "model/invariant.h"
#include "base/clock.h"

#include "http/replies.h"
#include "http/request_body.h"
#include "http/response_gzip.h"
#include "live_session.h"
#include "submit.h"

/* A simulate, compare or characterize request's own state
 * (request_state.part).  A characterisation keeps its request in ch (whose
 * ch.req is the one run and freed) and its fits in fits. */
struct simulation {
    request_state *rs;
    api_request req;
    int characterize;
    api_characterize ch;
    char_result fits[API_MAX_MODELS];
    api_format format;
    sim_result results[API_MAX_MODELS];
    int rc[API_MAX_MODELS];
    api_error errs[API_MAX_MODELS];
    request_work work[API_MAX_MODELS];
    atomic_int pending; /* models not finished */
    atomic_int started; /* models begun */
    live_link live;     /* its X-Live-Session (live_session.h); live.session NULL: none */
    struct simulation *next, *prev; /* the server's inflight list */
};

static void simulation_free(void *part)
{
    struct simulation *sim = part;
    api_request_free(&sim->req);
    api_characterize_free(&sim->ch);
    api_results_free(sim->results, API_MAX_MODELS);
    free(sim);
}

static int wants_csv(struct MHD_Connection *conn)
{
    const char *f = MHD_lookup_connection_value(conn, MHD_GET_ARGUMENT_KIND, "format");
    if (f)
        return strcmp(f, "csv") == 0;
    const char *accept = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_ACCEPT);
    return accept && strstr(accept, "text/csv") != NULL;
}

static void inflight_link(server *s, struct simulation *sim)
{
    ms_mutex_lock(&s->inflight_lock);
    sim->prev = NULL;
    sim->next = s->inflight;
    if (s->inflight)
        s->inflight->prev = sim;
    s->inflight = sim;
    ms_mutex_unlock(&s->inflight_lock);
}

static void inflight_unlink(server *s, struct simulation *sim)
{
    ms_mutex_lock(&s->inflight_lock);
    if (sim->prev)
        sim->prev->next = sim->next;
    else
        s->inflight = sim->next;
    if (sim->next)
        sim->next->prev = sim->prev;
    sim->next = sim->prev = NULL;
    ms_mutex_unlock(&s->inflight_lock);
}

void simulations_cancel_all(server *s)
{
    ms_mutex_lock(&s->inflight_lock);
    for (struct simulation *sim = s->inflight; sim; sim = sim->next)
        atomic_store(&sim->rs->cancel, 1);
    ms_mutex_unlock(&s->inflight_lock);
}

/* Any thread, rs suspended and none of its models in the pool: answers
 * err now (a superseded request, or one whose turn was refused). */
static void answer_now(struct simulation *sim, const api_error *err, const char *retry)
{
    request_state *rs = sim->rs;
    if (api_encode_error(err, &rs->resp) != 0)
        rs->resp.status = 500; /* body stays NULL: MHD thread sends a bare 500 */
    if (retry) {
        rs->resp_header = "Retry-After";
        snprintf(rs->resp_header_value, sizeof rs->resp_header_value, "%s", retry);
    }
    inflight_unlink(rs->srv, sim);
    complete_async(rs);
}

static void superseded_error(api_error *err)
{
    api_error_set(err, 409, "superseded", NULL,
                  "a newer request of the same X-Live-Session arrived; this one was stopped");
}

/* On the worker finishing a live request: the request parked behind it
 * is given to the pool, or answered 503 here if the pool refuses it. */
static void live_pass_on(struct simulation *sim)
{
    if (!sim->live.pool)
        return; /* not a live request */
    int rc = 0;
    live_link *next = live_finished(sim->rs->srv->live, &sim->live, &rc);
    if (!next)
        return;
    struct simulation *n = next->owner;
    api_error err;
    char retry[16];
    metrics_count_rejected();
    refusal_error(n->rs, rc, &err, retry, sizeof retry);
    answer_now(n, &err, retry);
}

/* Runs on the worker that completed the request's last model. */
static void finish_request(struct simulation *sim)
{
    request_state *rs = sim->rs;
    api_error err;
    int failed = 0;
    for (int i = 0; i < sim->req.model_count && !failed; i++)
        if (sim->rc[i] != 0) {
            err = sim->errs[i];
            failed = 1;
        }
    if (atomic_load(&sim->live.superseded)) { /* whatever its models did */
        superseded_error(&err);
        failed = 1;
    }
    api_characterize ch = sim->ch;
    ch.req = sim->req; /* a shallow view: sim->req owns it */
    if (!failed && (sim->characterize ? api_characterize_encode(&ch, sim->fits, &rs->resp)
                                      : api_encode(&sim->req, sim->results, sim->format, &rs->resp)) != 0) {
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
    api_results_free(sim->results, API_MAX_MODELS);
    /* results, states and divergence are gone: only the response is held now */
    size_t solved = api_request_solve_bytes(&sim->req);
    if (solved > rs->reserved)
        solved = rs->reserved;
    budget_release(rs->srv->budget, solved);
    rs->reserved -= solved;
    response_gzip_apply(rs); /* here, not on MHD's thread */
    if (rs->resp.status == 503 && !rs->resp_header) {
        rs->resp_header = "Retry-After";
        snprintf(rs->resp_header_value, sizeof rs->resp_header_value, "%u", retry_after_s(rs));
    }
    live_pass_on(sim); /* its models have returned: the next of its session may run */
    inflight_unlink(rs->srv, sim);
    complete_async(rs);
}

/* Model i within what is left of the request's deadline.  Returns the
 * model's rc with sim->errs[i] filled on failure. */
static int run_model_in_time(struct simulation *sim, int i)
{
    const request_state *rs = sim->rs;
    const double now = clock_mono_s();
    const int first = atomic_fetch_add(&sim->started, 1) == 0;
    if (first && sim->live.pool)
        live_started(rs->srv->live, &sim->live);
    if (atomic_load(&sim->live.superseded)) { /* answered 409 by finish_request */
        superseded_error(&sim->errs[i]);
        return -ECANCELED;
    }
    if (rs->deadline > 0 && now >= rs->deadline) {
        if (first)
            api_error_set(&sim->errs[i], 503, "busy", NULL,
                          "waited %.1f s in the queue, past the request's deadline of %g s; retry later",
                          now - rs->t0, rs->srv->cfg.limits.deadline_s);
        else
            api_error_set(&sim->errs[i], 504, "deadline_exceeded", NULL,
                          "the request's deadline of %g s passed before model %s started",
                          rs->srv->cfg.limits.deadline_s, dyn_model_name(sim->req.models[i]));
        return -ETIMEDOUT;
    }
    /* a shallow copy: each model gets the time left, the rest is shared read-only */
    api_characterize mine = sim->ch;
    mine.req = sim->req;
    if (rs->deadline > 0) /* a characterisation's six runs share it */
        mine.req.sim.solver.max_wall_s =
            (rs->deadline - now) / (sim->characterize ? 2 * CHAR_DIRECTION_COUNT : 1);
    return sim->characterize ? api_characterize_model(&mine, i, &sim->fits[i], &sim->errs[i])
                             : api_run_model(&mine.req, i, &sim->results[i], &sim->errs[i]);
}

static void model_work(pool_item *item)
{
    request_work *w = (request_work *)item;
    request_state *rs = w->rs;
    struct simulation *sim = rs->part;
    const int i = w->index;
    if (item->reserved)
        rs->reserved = item->reserved; /* only the batch's first item carries it */
    const double t0 = clock_mono_s();
    sim->rc[i] = run_model_in_time(sim, i);
    /* a failed model's results are empty: its wall time is measured here,
     * so a run cut by the deadline counts as the time it took */
    const double wall = sim->rc[i] == 0 ? sim->results[i].stats.wall_seconds : clock_mono_s() - t0;
    metrics_observe_simulation(wall, sim->results[i].stats.steps);
    int before = atomic_fetch_sub_explicit(&sim->pending, 1, memory_order_acq_rel);
    MS_INVARIANT(before >= 1); /* one decrement per model started */
    if (before == 1)
        finish_request(sim);
}

/* The request's part, attached to rs so that on_completed frees it; NULL
 * when out of memory. */
static struct simulation *simulation_new(request_state *rs)
{
    struct simulation *sim = calloc(1, sizeof *sim);
    if (!sim)
        return NULL;
    sim->rs = rs;
    sim->format = wants_csv(rs->conn) ? API_CSV : API_JSON;
    rs->part = sim;
    rs->free_part = simulation_free;
    return sim;
}

/* The body by its endpoint's rules; a characterisation's api_request
 * moves into sim->req, so the rest runs as for a comparison. */
static int decode_request(request_state *rs, struct simulation *sim, api_error *err)
{
    const api_limits *lim = &rs->srv->cfg.limits;
    const char *body = rs->body ? rs->body : "";
    if (rs->kind != REQ_CHARACTERIZE) {
        const api_kind kind = rs->kind == REQ_SIMULATE ? API_SIMULATE : API_COMPARE;
        return api_request_decode(body, rs->len, kind, lim, &sim->req, err);
    }
    sim->characterize = 1;
    int rc = api_characterize_decode(body, rs->len, lim, &sim->ch, err);
    sim->req = sim->ch.req;
    memset(&sim->ch.req, 0, sizeof sim->ch.req); /* owned by sim->req now */
    return rc;
}

/* submit_and_suspend for a request of a live session (routes.c checked
 * the value): it joins its session, a predecessor taken out of the queue
 * is answered 409 now, and rs is suspended unless refused. */
static int submit_live(struct simulation *sim, const char *name, pool_item **items, size_t n)
{
    request_state *rs = sim->rs;
    live_link *l = &sim->live;
    int rc = submit_prepare(rs, &l->opts, l->id);
    if (rc != 0)
        return rc;
    l->pool = rs->srv->workers;
    l->cancel = &rs->cancel;
    l->owner = sim;
    l->n = n;
    memcpy(l->items, items, n * sizeof *items);
    snprintf(l->client, sizeof l->client, "%s", rs->client.text);
    live_link *superseded = NULL;
    rc = live_arrive(rs->srv->live, name, l, &superseded);
    if (superseded) {
        api_error err;
        superseded_error(&err);
        answer_now(superseded->owner, &err, NULL);
    }
    if (rc < 0)
        return rc;
    submit_suspend(rs); /* in the pool (1) or parked behind its predecessor (0) */
    return 0;
}

enum MHD_Result start_simulation(request_state *rs)
{
    server *s = rs->srv;
    rs->work_started = 1;
    struct simulation *sim = simulation_new(rs);
    if (!sim)
        return send_error(rs, 503, "busy", "the server is out of memory; retry", "Retry-After", "2");
    api_error err;
    if (decode_request(rs, sim, &err) != 0)
        return send_api_error(rs, &err);
    body_release(rs); /* not needed any more: bound memory per request */
    if (atomic_load(&s->shutting_down))
        return send_error(rs, 503, "shutting_down", "the server is shutting down", "Retry-After", "5");
    sim->req.sim.solver.cancel = &rs->cancel;
    sim->req.sim.solver.yield = pool_yield; /* one client cannot hold every worker (pool.h) */
    sim->req.sim.solver.yield_ctx = s->workers;
    rs->cost = api_request_cost_bytes(&sim->req);
    const int n = sim->req.model_count;
    pool_item *items[API_MAX_MODELS];
    for (int i = 0; i < n; i++) {
        sim->work[i] = (request_work){.item.work = model_work, .rs = rs, .index = i};
        items[i] = &sim->work[i].item;
    }
    atomic_store(&sim->pending, n);
    inflight_link(s, sim);
    const char *live = MHD_lookup_connection_value(rs->conn, MHD_HEADER_KIND, "X-Live-Session");
    int rc = live ? submit_live(sim, live, items, (size_t)n) : submit_and_suspend(rs, items, (size_t)n);
    if (rc != 0) {
        inflight_unlink(s, sim);
        return refuse_full(rs, rc);
    }
    return MHD_YES;
}
