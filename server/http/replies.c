/* replies.c - see replies.h. */
#include "replies.h"
#include "model/bulk.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "sched/budget.h"

#include "request_body.h"
#include "response_gzip.h"

/* 1 when the reply must go out in the first callback (see replies.h). */
static int reply_now(const request_state *rs)
{
    if (rs->must_close)
        return 1;
    struct MHD_Connection *conn = rs->conn;
    const char *expect = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_EXPECT);
    if (expect && strcasecmp(expect, "100-continue") == 0)
        return 1;
    const char *cl = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_LENGTH);
    return cl && strtoull(cl, NULL, 10) > DISCARD_LIMIT;
}

enum MHD_Result reply_queue(request_state *rs, unsigned status, struct MHD_Response *r)
{
    if (rs->in_first_call && !rs->deferred && !reply_now(rs)) {
        rs->deferred = r;
        rs->deferred_status = status;
        return MHD_YES;
    }
    if (rs->must_close)
        MHD_add_response_header(r, MHD_HTTP_HEADER_CONNECTION, "close");
    conn_track_replied(rs->track);
    enum MHD_Result ret = MHD_queue_response(rs->conn, status, r);
    MHD_destroy_response(r);
    return ret;
}

enum MHD_Result reply_send_deferred(request_state *rs)
{
    struct MHD_Response *r = rs->deferred;
    rs->deferred = NULL;
    conn_track_replied(rs->track);
    enum MHD_Result ret = MHD_queue_response(rs->conn, rs->deferred_status, r);
    MHD_destroy_response(r);
    return ret;
}

void reply_drop_deferred(request_state *rs)
{
    if (rs->deferred)
        MHD_destroy_response(rs->deferred);
    rs->deferred = NULL;
}

void reply_add_common_headers(const server *s, struct MHD_Response *r, const char *type)
{
    if (type)
        MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, type);
    MHD_add_response_header(r, "X-Served-By", s->cfg.served_by);
    MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
    if (s->cfg.cors_origin[0]) {
        MHD_add_response_header(r, "Access-Control-Allow-Origin", s->cfg.cors_origin);
        MHD_add_response_header(r, "Vary", "Origin");
    }
}

/* A response body large enough that a slow reader matters (conn_guard.h):
 * sent through the tracked sender below.  MHD gives a reader-callback
 * response a copy block of its block size, allocated with it. */
#define TRACKED_MIN ((size_t)64 << 10)

/* One body being sent: exactly one of owned, shared, fd is set. */
typedef struct tracked_body {
    char *owned;             /* bulk memory, freed with the reply */
    const static_gz *shared; /* a cached stream, one reference */
    int fd;                  /* a file read with pread, closed with the reply; -1: none */
    size_t len;
    conn_track *track;       /* NULL: progress not reported (HEAD, small, untracked) */
    budget *budget;
    size_t reserved;         /* budget bytes released with the reply */
} tracked_body;

static const char *body_bytes(const tracked_body *t)
{
    return t->owned ? t->owned : t->shared ? t->shared->data : NULL;
}

/* On MHD's thread, while the connection (and so its track) is alive. */
static ssize_t read_tracked(void *cls, uint64_t pos, char *buf, size_t max)
{
    tracked_body *t = cls;
    if (pos >= t->len)
        return MHD_CONTENT_READER_END_OF_STREAM;
    size_t n = t->len - (size_t)pos < max ? t->len - (size_t)pos : max;
    if (t->fd >= 0) {
        ssize_t k;
        do
            k = pread(t->fd, buf, n, (off_t)pos);
        while (k < 0 && errno == EINTR);
        if (k <= 0)
            return MHD_CONTENT_READER_END_WITH_ERROR; /* the file shrank or failed: cut the reply */
        n = (size_t)k;
    } else {
        memcpy(buf, body_bytes(t) + pos, n);
    }
    conn_track_sent(t->track, (size_t)pos + n);
    return (ssize_t)n;
}

/* When MHD is done with the response (sent, or connection gone): the
 * memory and its reservation go together. */
static void free_tracked(void *cls)
{
    tracked_body *t = cls;
    bulk_free(t->owned);
    static_gz_drop(t->shared);
    if (t->fd >= 0)
        close(t->fd);
    if (t->reserved)
        budget_release(t->budget, t->reserved);
    free(t);
}

/* Frees what a body that never became a response holds (its reservation
 * is taken only once the response exists). */
static void drop_body(const tracked_body *src)
{
    bulk_free(src->owned);
    static_gz_drop(src->shared);
    if (src->fd >= 0)
        close(src->fd);
}

/*
 * The budget bytes a tracked reply holds until MHD frees it: MHD's copy
 * block and the body, unless it is shared or the request's own reservation
 * (rs->reserved, taken over here) counts it already.  A body of its own
 * made on MHD's thread (a GET, a kept job result) is admitted here: -EAGAIN
 * when it does not fit now.  The rest is counted even past the limit: a
 * reply of work the pool admitted (its memory is held already), and a
 * static file's block (at most one per connection, so the page loads while
 * the workers fill the budget).
 */
static int reserve_reply(request_state *rs, const tracked_body *t, size_t *held)
{
    budget *b = rs->srv->budget;
    const size_t block = t->len < TRACKED_MIN ? t->len : TRACKED_MIN;
    const size_t own = t->owned ? t->len : 0;
    const size_t want = block + (own > rs->reserved ? own - rs->reserved : 0);
    if (rs->kind != REQ_PLAIN || own == 0)
        budget_charge(b, want);
    else if (budget_try_reserve(b, want) != 0)
        return -EAGAIN;
    *held = want + rs->reserved;
    rs->reserved = 0;
    return 0;
}

/* Small or HEAD bodies as MHD takes them (no progress to watch). */
static struct MHD_Response *untracked_response(const tracked_body *src)
{
    if (src->fd >= 0)
        return MHD_create_response_from_fd((uint64_t)src->len, src->fd);
    return MHD_create_response_from_buffer_with_free_callback(src->len, src->owned, bulk_free);
}

/*
 * The one sender of reply bodies (see replies.h): src's contents pass to
 * the response, also on failure.  Returns 0 with *out, -EAGAIN (the budget
 * cannot hold it now) or -ENOMEM.
 */
static int create_response(request_state *rs, const tracked_body *src, struct MHD_Response **out)
{
    const int head = strcmp(rs->method, MHD_HTTP_METHOD_HEAD) == 0;
    const int watched = src->len >= TRACKED_MIN && rs->track && !head;
    *out = NULL;
    if (!watched && !src->shared) {
        *out = untracked_response(src);
        if (!*out && src->fd >= 0)
            close(src->fd);
        else if (!*out)
            bulk_free(src->owned);
        return *out ? 0 : -ENOMEM;
    }
    tracked_body *t = malloc(sizeof *t);
    size_t held = 0;
    int rc = !t ? -ENOMEM : watched ? reserve_reply(rs, src, &held) : 0;
    if (rc != 0) {
        free(t);
        drop_body(src);
        return rc;
    }
    *t = *src;
    t->track = watched ? rs->track : NULL;
    t->budget = rs->srv->budget;
    t->reserved = held;
    const size_t block = src->len < TRACKED_MIN ? (src->len ? src->len : 1) : TRACKED_MIN;
    *out = MHD_create_response_from_callback(src->len, block, read_tracked, t, free_tracked);
    if (!*out) {
        free_tracked(t);
        return -ENOMEM;
    }
    if (watched)
        conn_track_sending(rs->track, src->len);
    return 0;
}

/* The 503 for a reply the budget cannot hold now (small: never tracked). */
static enum MHD_Result send_busy(request_state *rs)
{
    return send_error(rs, 503, "busy", "the server's memory budget cannot hold this reply now; retry",
                      "Retry-After", "2");
}

enum MHD_Result send_owned(request_state *rs, int status, const char *type, char *body, size_t len,
                           const char *extra_name, const char *extra_value)
{
    const tracked_body src = {.owned = body, .fd = -1, .len = len};
    struct MHD_Response *r;
    int rc = create_response(rs, &src, &r);
    if (rc == -EAGAIN)
        return send_busy(rs);
    if (rc != 0)
        return MHD_NO;
    reply_add_common_headers(rs->srv, r, type);
    if (strncmp(rs->path, "/api/", 5) == 0 || strcmp(rs->path, "/metrics") == 0)
        MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    if (extra_name)
        MHD_add_response_header(r, extra_name, extra_value);
    if (status == 503 && !(extra_name && strcasecmp(extra_name, "Retry-After") == 0))
        MHD_add_response_header(r, "Retry-After", RETRY_AFTER_DEFAULT_S);
    response_gzip_headers(rs, r);
    rs->status = status;
    rs->bytes = len;
    return reply_queue(rs, (unsigned)status, r);
}

/* A 304 is never read: MHD sends no body for it (RFC 9110 15.4.5). */
static ssize_t read_nothing(void *cls, uint64_t pos, char *buf, size_t max)
{
    (void)cls;
    (void)pos;
    (void)buf;
    (void)max;
    return MHD_CONTENT_READER_END_WITH_ERROR;
}

struct MHD_Response *reply_not_modified(uint64_t len_of_200)
{
    return MHD_create_response_from_callback(len_of_200, 4096, read_nothing, NULL, NULL);
}

int reply_file_response(request_state *rs, int fd, size_t len, const static_gz *gz, struct MHD_Response **out)
{
    const tracked_body src = {.shared = gz, .fd = gz ? -1 : fd, .len = gz ? gz->len : len};
    if (gz)
        close(fd);
    return create_response(rs, &src, out);
}

int reply_create(request_state *rs, char *body, size_t len, struct MHD_Response **out)
{
    const tracked_body src = {.owned = body, .fd = -1, .len = len};
    return create_response(rs, &src, out);
}

enum MHD_Result reply_busy(request_state *rs)
{
    return send_busy(rs);
}

enum MHD_Result send_buf(request_state *rs, int status, const char *type, outbuf *b,
                         const char *extra_name, const char *extra_value)
{
    size_t len = 0;
    char *body = outbuf_steal(b, &len);
    rs->gzipped = 0; /* built here, as identity (an error after a gzip'd body failed) */
    if (!body)
        return MHD_NO;
    return send_owned(rs, status, type, body, len, extra_name, extra_value);
}

enum MHD_Result send_error(request_state *rs, int status, const char *code, const char *message,
                           const char *extra_name, const char *extra_value)
{
    api_error e;
    api_error_set(&e, status, code, NULL, "%s", message);
    outbuf b;
    outbuf_init(&b, 0);
    api_error_write_json(&b, &e);
    return send_buf(rs, status, "application/json", &b, extra_name, extra_value);
}

enum MHD_Result send_api_error(request_state *rs, const api_error *e)
{
    outbuf b;
    outbuf_init(&b, 0);
    api_error_write_json(&b, e);
    return send_buf(rs, e->status, "application/json", &b, NULL, NULL);
}

enum MHD_Result send_preflight(request_state *rs)
{
    rs->status = 204;
    struct MHD_Response *r = MHD_create_response_from_buffer(0, NULL, MHD_RESPMEM_PERSISTENT);
    if (!r)
        return MHD_NO;
    reply_add_common_headers(rs->srv, r, "text/plain");
    MHD_add_response_header(r, "Access-Control-Allow-Methods", "GET, HEAD, POST, DELETE, OPTIONS");
    MHD_add_response_header(r, "Access-Control-Allow-Headers", "Content-Type, Accept, Prefer, X-Request-Id, X-Job-Token, X-Live-Session");
    MHD_add_response_header(r, "Access-Control-Expose-Headers", "Location, Retry-After, X-Served-By");
    MHD_add_response_header(r, "Access-Control-Max-Age", "600");
    return reply_queue(rs, MHD_HTTP_NO_CONTENT, r);
}

enum MHD_Result send_prepared(request_state *rs)
{
    if (!rs->resp.body)
        return send_error(rs, 500, "internal", "out of memory", NULL, NULL);
    char *body = rs->resp.body;
    rs->resp.body = NULL;
    return send_owned(rs, rs->resp.status, rs->resp.content_type, body, rs->resp.len, rs->resp_header,
                      rs->resp_header ? rs->resp_header_value : NULL);
}
