/* request_body.c - see request_body.h. */
#include "request_body.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

void body_release(request_state *rs)
{
    free(rs->body);
    rs->body = NULL;
    rs->cap = 0;
    if (rs->body_reserved)
        budget_release(rs->srv->budget, rs->body_reserved);
    rs->body_reserved = 0;
    upload_share_give(rs->srv->uploads, &rs->client, rs->body_share);
    rs->body_share = 0;
}

static int body_grow(request_state *rs, size_t need, size_t max_body)
{
    size_t cap = rs->cap ? rs->cap : 4096;
    while (cap < need)
        cap *= 2;
    if (cap > max_body)
        cap = max_body;
    /* the buffer's growth is reserved first: uploads count against the same
     * budget as results and responses (budget.h), without waiting on MHD's
     * thread; past UPLOAD_SMALL also against the client's share of it */
    const size_t share = upload_share_bytes(cap) - rs->body_share;
    if (upload_share_take(rs->srv->uploads, &rs->client, share) != 0)
        return -EAGAIN;
    if (budget_try_reserve(rs->srv->budget, cap - rs->cap) != 0) {
        upload_share_give(rs->srv->uploads, &rs->client, share);
        return -EAGAIN;
    }
    rs->body_share += share;
    rs->body_reserved += cap - rs->cap;
    char *p = realloc(rs->body, cap);
    if (!p)
        return -ENOMEM;
    rs->body = p;
    rs->cap = cap;
    return 0;
}

/* Reads n more bytes of a body we do not keep; closes past DISCARD_LIMIT. */
static enum MHD_Result discard(request_state *rs, size_t n)
{
    body_release(rs);
    rs->discarded += n;
    return rs->discarded > DISCARD_LIMIT ? MHD_NO : MHD_YES;
}

enum MHD_Result body_take(request_state *rs, const char *data, size_t n)
{
    const size_t max_body = rs->srv->cfg.max_body;
    conn_track_received(rs->track, n);
    metrics_count_body_bytes(n);
    if (rs->deferred || rs->too_large || rs->over_budget) /* answered, or to be: keep the reply readable */
        return discard(rs, n);
    if (n > max_body - rs->len) {
        rs->too_large = 1;
        return discard(rs, n);
    }
    if (rs->len + n > rs->cap) {
        int rc = body_grow(rs, rs->len + n, max_body);
        if (rc == -EAGAIN) { /* answered 503 after the body (routes.c) */
            rs->over_budget = 1;
            return discard(rs, n);
        }
        if (rc != 0)
            return MHD_NO;
    }
    memcpy(rs->body + rs->len, data, n);
    rs->len += n;
    return MHD_YES;
}
