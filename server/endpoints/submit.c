/* submit.c - see submit.h. */
#include "submit.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>

#include "model/invariant.h"
#include "base/clock.h"

#include "queue_status.h"
#include "http/replies.h"

/* The gate opens at 2 (the suspend and the completion each take one); the
 * second to pass resumes.  Reads nothing of rs after its decrement. */
static void resume_if_last(request_state *rs, struct MHD_Connection *conn)
{
    int before = atomic_fetch_sub_explicit(&rs->gate, 1, memory_order_acq_rel);
    MS_INVARIANT(before == 1 || before == 2);
    if (before == 1)
        MHD_resume_connection(conn);
}

int submit_prepare(request_state *rs, pool_batch_opts *o, char *id_buf)
{
    server *s = rs->srv;
    const char *id = MHD_lookup_connection_value(rs->conn, MHD_HEADER_KIND, "X-Request-Id");
    if (id && !queue_id_valid(id))
        id = NULL; /* not of our form (a proxy's, say): the request has no id */
    if (id)
        snprintf(id_buf, FQ_ID_MAX + 1, "%s", id);
    if (s->cfg.limits.deadline_s > 0 && rs->deadline == 0)
        rs->deadline = rs->t0 + s->cfg.limits.deadline_s;
    const double wait = pool_estimate_wait(s->workers, rs->client.text, 0); /* what waits, not a guess */
    if (rs->deadline > 0 && clock_mono_s() + wait > rs->deadline)
        return -ETIME;
    atomic_store(&rs->gate, 2);
    *o = (pool_batch_opts){.client = rs->client.text, .cost = rs->cost, .deadline = rs->deadline,
                           .id = id ? id_buf : NULL};
    return 0;
}

void submit_suspend(request_state *rs)
{
    struct MHD_Connection *conn = rs->conn;
    MHD_suspend_connection(conn);
    resume_if_last(rs, conn);
}

int submit_and_suspend(request_state *rs, pool_item **items, size_t n)
{
    pool_batch_opts o;
    char id[FQ_ID_MAX + 1];
    int rc = submit_prepare(rs, &o, id);
    if (rc == 0)
        rc = pool_submit_fair(rs->srv->workers, &o, items, n);
    if (rc == 0)
        submit_suspend(rs);
    return rc;
}

void complete_async(request_state *rs)
{
    struct MHD_Connection *conn = rs->conn;
    atomic_store_explicit(&rs->done, 1, memory_order_release);
    resume_if_last(rs, conn); /* rs is MHD's thread's again: not touched after */
}

unsigned retry_after_s(const request_state *rs)
{
    double w = ceil(pool_estimate_wait(rs->srv->workers, rs->client.text, 1));
    return w < 1 ? 1 : w > 120 ? 120 : (unsigned)w;
}

void refusal_error(request_state *rs, int rc, api_error *err, char *retry, size_t cap)
{
    snprintf(retry, cap, "%u", rc == -EPIPE ? 5 : retry_after_s(rs));
    switch (rc) {
    case -EPIPE:
        api_error_set(err, 503, "shutting_down", NULL, "the server is shutting down");
        break;
    case -E2BIG:
        api_error_set(err, 503, "over_budget", NULL,
                      "the request needs %zu MB, more than the server's memory budget of %zu MB; ask for fewer samples or models",
                      rs->cost >> 20, budget_limit(rs->srv->budget) >> 20);
        break;
    case -ETIME:
        api_error_set(err, 503, "busy", NULL,
                      "the queue would not reach this request within its deadline of %g s; retry later",
                      rs->srv->cfg.limits.deadline_s);
        break;
    case -EDQUOT:
        api_error_set(err, 503, "busy", NULL, "this client has %u requests waiting already; retry when they are answered",
                      rs->srv->cfg.client_queue);
        break;
    case -EUSERS:
        api_error_set(err, 503, "busy", NULL,
                      "X-Live-Session: this client has as many live sessions with requests in flight as the server allows "
                      "(%u; %u in all); retry when one is answered",
                      rs->srv->cfg.client_live_sessions, rs->srv->cfg.live_sessions);
        break;
    default:
        api_error_set(err, 503, "busy", NULL, "the queue is full; retry shortly");
        break;
    }
}

enum MHD_Result refuse_full(request_state *rs, int rc)
{
    metrics_count_rejected();
    char retry[16];
    api_error err;
    refusal_error(rs, rc, &err, retry, sizeof retry);
    return send_error(rs, 503, err.code, err.message, "Retry-After", retry);
}
