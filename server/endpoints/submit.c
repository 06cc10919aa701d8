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

int submit_and_suspend(request_state *rs, pool_item **items, size_t n)
{
    server *s = rs->srv;
    const char *id = MHD_lookup_connection_value(rs->conn, MHD_HEADER_KIND, "X-Request-Id");
    if (id && !queue_id_valid(id))
        id = NULL; /* not of our form (a proxy's, say): the request has no id */
    if (s->cfg.limits.deadline_s > 0 && rs->deadline == 0)
        rs->deadline = rs->t0 + s->cfg.limits.deadline_s;
    const double wait = pool_estimate_wait(s->workers, rs->client.text, 0); /* what waits, not a guess */
    if (rs->deadline > 0 && clock_mono_s() + wait > rs->deadline)
        return -ETIME;
    atomic_store(&rs->gate, 2);
    const pool_batch_opts o = {.client = rs->client.text, .cost = rs->cost, .deadline = rs->deadline, .id = id};
    int rc = pool_submit_fair(s->workers, &o, items, n);
    if (rc != 0)
        return rc;
    struct MHD_Connection *conn = rs->conn;
    MHD_suspend_connection(conn);
    resume_if_last(rs, conn);
    return 0;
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

enum MHD_Result refuse_full(request_state *rs, int rc)
{
    metrics_count_rejected();
    char retry[16], msg[160];
    snprintf(retry, sizeof retry, "%u", rc == -EPIPE ? 5 : retry_after_s(rs));
    const char *code = "busy";
    switch (rc) {
    case -EPIPE:
        code = "shutting_down";
        snprintf(msg, sizeof msg, "the server is shutting down");
        break;
    case -E2BIG:
        code = "over_budget";
        snprintf(msg, sizeof msg, "the request needs %zu MB, more than the server's memory budget of %zu MB; ask for fewer samples or models",
                 rs->cost >> 20, budget_limit(rs->srv->budget) >> 20);
        break;
    case -ETIME:
        snprintf(msg, sizeof msg, "the queue would not reach this request within its deadline of %g s; retry later",
                 rs->srv->cfg.limits.deadline_s);
        break;
    case -EDQUOT:
        snprintf(msg, sizeof msg, "this client has %u requests waiting already; retry when they are answered",
                 rs->srv->cfg.client_queue);
        break;
    default:
        snprintf(msg, sizeof msg, "the queue is full; retry shortly");
        break;
    }
    return send_error(rs, 503, code, msg, "Retry-After", retry);
}
