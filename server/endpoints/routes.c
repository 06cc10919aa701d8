/* routes.c - see routes.h. */
#include "routes.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "base/clock.h"
#include "get_endpoints.h"
#include "http/replies.h"
#include "http/request_body.h"
#include "http/response_gzip.h"
#include "http/strict_http.h"
#include "live_session.h"
#include "simulations.h"
#include "sweep_endpoints.h"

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
    {"/metrics", EP_METRICS, ROUTE_GET},           {"/api/v1/queue", EP_QUEUE, ROUTE_GET},
    {"/api/v1/characterize", EP_CHARACTERIZE, ROUTE_POST},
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

typedef struct framing {
    int content_lengths, differing;
    const char *first_length;
    int transfer_encodings;
    const char *transfer_encoding;
} framing;

static enum MHD_Result count_framing(void *cls, enum MHD_ValueKind kind, const char *key, const char *value)
{
    (void)kind;
    framing *f = cls;
    if (strcasecmp(key, MHD_HTTP_HEADER_CONTENT_LENGTH) == 0) {
        if (f->content_lengths++ == 0)
            f->first_length = value;
        else if (strcmp(value, f->first_length) != 0)
            f->differing = 1;
    } else if (strcasecmp(key, MHD_HTTP_HEADER_TRANSFER_ENCODING) == 0) {
        f->transfer_encodings++;
        f->transfer_encoding = value;
    }
    return MHD_YES;
}

/*
 * The body's framing, which libmicrohttpd 0.9.75 takes on trust: it lets
 * Transfer-Encoding win over Content-Length, reads the first of several
 * Content-Lengths, and reads an unknown transfer coding's body until the
 * connection closes.  Each is a request-smuggling hazard behind a proxy
 * that decides otherwise (RFC 9112 6.1, 6.3): refuse and close.  Returns
 * 1 when the request may go on; 0 when an error was queued (*ret: MHD's
 * answer to that).
 */
static int check_framing(request_state *rs, enum MHD_Result *ret)
{
    framing f = {0};
    MHD_get_connection_values(rs->conn, MHD_HEADER_KIND, count_framing, &f);
    const char *problem = NULL;
    int status = 400;
    if (f.transfer_encodings && f.content_lengths)
        problem = "send Content-Length or Transfer-Encoding, not both";
    else if (f.differing)
        problem = "the request has Content-Length headers that differ";
    else if (f.transfer_encodings > 1 || (f.transfer_encodings && strcasecmp(f.transfer_encoding, "chunked") != 0)) {
        /* 0.9.75 compares the value as is: "chunked " is not chunked to it,
         * and it would read that body until the connection closes */
        problem = strncasecmp(f.transfer_encoding, "chunked", 7) == 0 && f.transfer_encodings == 1
                      ? "send Transfer-Encoding: chunked with nothing after it; the HTTP library reads anything else as another coding"
                      : "the only transfer coding accepted is a single \"chunked\"";
        status = 501;
    }
    if (!problem)
        return 1;
    rs->must_close = 1;
    rs->ep = EP_OTHER;
    *ret = send_error(rs, status, status == 501 ? "not_implemented" : "bad_request", problem, NULL, NULL);
    return 0;
}

/* A head libmicrohttpd parsed leniently (strict_http.h): 400 naming the
 * header, then close.  Returns 1 when the request may go on; 0 when the
 * error was queued (*ret: MHD's answer to that). */
static int check_strict(request_state *rs, const char *method, const char *url, const char *version,
                        enum MHD_Result *ret)
{
    strict_http_problem p;
    if (strict_http_check(rs->conn, method, url, version, &p))
        return 1;
    char field[96];
    snprintf(field, sizeof field, "%.*s", (int)(p.field_len < 95 ? p.field_len : 95), p.field);
    api_error e;
    api_error_set(&e, 400, "bad_request", field, "%s", p.message);
    rs->must_close = 1;
    rs->ep = EP_OTHER;
    *ret = send_api_error(rs, &e);
    return 0;
}

/* A POST endpoint: refuses what cannot succeed before reading the body. */
static enum MHD_Result accept_post(request_state *rs, const route *rt, const char *method)
{
    struct MHD_Connection *conn = rs->conn;
    if (strcmp(method, MHD_HTTP_METHOD_POST) != 0)
        return send_error(rs, 405, "method_not_allowed", "this endpoint takes POST",
                          MHD_HTTP_HEADER_ALLOW, "POST");
    if (!content_type_ok(conn))
        return send_error(rs, 415, "unsupported_media_type",
                          "send the request as Content-Type: application/json", NULL, NULL);
    const char *cl = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_LENGTH);
    if (cl && strtoull(cl, NULL, 10) > rs->srv->cfg.max_body)
        return send_error(rs, 413, "body_too_large", "the request body is larger than the limit",
                          NULL, NULL);
    rs->is_post = 1;
    rs->kind = rt->ep == EP_SIMULATE       ? REQ_SIMULATE
               : rt->ep == EP_COMPARE      ? REQ_COMPARE
               : rt->ep == EP_CHARACTERIZE ? REQ_CHARACTERIZE
                                           : REQ_SWEEP;
    response_gzip_wanted(rs);
    return MHD_YES; /* wait for the body */
}

typedef struct live_header {
    int count;
    const char *value;
} live_header;

static enum MHD_Result count_live(void *cls, enum MHD_ValueKind kind, const char *key, const char *value)
{
    (void)kind;
    live_header *h = cls;
    if (strcasecmp(key, "X-Live-Session") == 0 && h->count++ == 0)
        h->value = value;
    return MHD_YES;
}

/* X-Live-Session (live_session.h) only on POST simulate and compare, once,
 * of its form: else 400 naming it.  Returns 1 when the request may go on;
 * 0 when the error was queued (*ret: MHD's answer to that). */
static int check_live_header(request_state *rs, const route *rt, const char *method, enum MHD_Result *ret)
{
    live_header h = {0};
    MHD_get_connection_values(rs->conn, MHD_HEADER_KIND, count_live, &h);
    if (h.count == 0)
        return 1;
    const char *problem = NULL;
    if (!rt || (rt->ep != EP_SIMULATE && rt->ep != EP_COMPARE) || strcmp(method, MHD_HTTP_METHOD_POST) != 0)
        problem = "X-Live-Session is taken only by POST /api/v1/simulate and POST /api/v1/compare";
    else if (h.count > 1)
        problem = "send one X-Live-Session header";
    else if (!h.value || !live_name_valid(h.value))
        problem = "X-Live-Session must be 1 to 64 characters of A-Z, a-z, 0-9, _ and -";
    if (!problem)
        return 1;
    api_error e;
    api_error_set(&e, 400, "bad_request", "X-Live-Session", "%s", problem);
    *ret = send_api_error(rs, &e);
    return 0;
}

/* Step 1 of routes.h, after the request_state exists. */
static enum MHD_Result route_request(request_state *rs, const char *url, const char *method)
{
    const route *rt = find_route(url);
    rs->ep = rt ? rt->ep : (strncmp(url, "/api/", 5) == 0 ? EP_OTHER : EP_STATIC);
    if (rs->srv->cfg.cors_origin[0] && strcmp(method, MHD_HTTP_METHOD_OPTIONS) == 0)
        return send_preflight(rs);
    enum MHD_Result refused;
    if (!check_live_header(rs, rt, method, &refused))
        return refused;
    if (!rt) {
        if (rs->ep == EP_OTHER)
            return send_error(rs, 404, "not_found", "no such endpoint", NULL, NULL);
        if (!is_get_or_head(method))
            return send_error(rs, 405, "method_not_allowed", "static files take GET or HEAD",
                              MHD_HTTP_HEADER_ALLOW, "GET, HEAD");
        return serve_static(rs, url);
    }
    if (rt->kind == ROUTE_SUBTREE)
        return serve_job(rs, url + strlen(rt->path), method);
    if (rt->kind == ROUTE_GET) {
        if (!is_get_or_head(method))
            return send_error(rs, 405, "method_not_allowed", "this endpoint takes GET or HEAD",
                              MHD_HTTP_HEADER_ALLOW, "GET, HEAD");
        return serve_get(rs, rt->ep);
    }
    return accept_post(rs, rt, method);
}

/* Keeps the value of the last header called `key` (see client_addr.h). */
static enum MHD_Result keep_last(void *cls, enum MHD_ValueKind kind, const char *key, const char *value)
{
    (void)kind;
    const char **last = cls;
    if (strcasecmp(key, "X-Forwarded-For") == 0)
        *last = value;
    return MHD_YES;
}

static void identify_client(request_state *rs)
{
    struct MHD_Connection *conn = rs->conn;
    const union MHD_ConnectionInfo *ci = MHD_get_connection_info(conn, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
    client_addr peer;
    client_addr_from_sockaddr(ci ? ci->client_addr : NULL, &peer);
    const trusted_proxies *tp = &rs->srv->cfg.proxies;
    if (tp->count == 0 || !trusted_proxies_contain(tp, peer.bytes)) {
        rs->client = peer;
        return;
    }
    const char *forwarded_for = NULL;
    MHD_get_connection_values(conn, MHD_HEADER_KIND, keep_last, &forwarded_for);
    const char *real_ip = MHD_lookup_connection_value(conn, MHD_HEADER_KIND, "X-Real-IP");
    client_addr_resolve(&peer, tp, forwarded_for, real_ip, &rs->client);
}

/* A connection over the per-address cap (conn_guard.h): 503, then close.
 * Returns 1 when refused (*ret: MHD's answer). */
static int refuse_over_cap(request_state *rs, int over_cap, enum MHD_Result *ret)
{
    if (!over_cap)
        return 0;
    metrics_count_conn_event(CONN_REFUSED_PER_ADDRESS);
    rs->must_close = 1;
    rs->ep = EP_OTHER;
    *ret = send_error(rs, 503, "too_many_connections",
                      "this address has as many connections open as the server allows; reuse one",
                      "Retry-After", "1");
    return 1;
}

static request_state *request_state_new(server *s, struct MHD_Connection *conn, const char *url,
                                        const char *method)
{
    request_state *rs = calloc(1, sizeof *rs);
    if (!rs)
        return NULL;
    atomic_fetch_add(&s->active, 1);
    rs->srv = s;
    rs->conn = conn;
    rs->track = conn_track_of(conn);
    rs->t0 = clock_mono_s();
    snprintf(rs->method, sizeof rs->method, "%s", method);
    snprintf(rs->path, sizeof rs->path, "%s", url);
    identify_client(rs);
    return rs;
}

enum MHD_Result on_request(void *cls, struct MHD_Connection *conn, const char *url,
                           const char *method, const char *version, const char *upload_data,
                           size_t *upload_size, void **con_cls)
{
    request_state *rs = *con_cls;
    if (!rs) {
        rs = request_state_new(cls, conn, url, method);
        if (!rs)
            return MHD_NO;
        *con_cls = rs;
        rs->in_first_call = 1;
        /* The headers are in, whatever becomes of the request: from here
         * the slow-client rules of a request apply (conn_guard.h), also to
         * one refused below, and the cap applies before its framing. */
        const int over_cap = conn_track_request_begun(rs->track);
        enum MHD_Result ret = MHD_YES;
        if (!refuse_over_cap(rs, over_cap, &ret) && check_strict(rs, method, url, version, &ret) &&
            check_framing(rs, &ret))
            ret = route_request(rs, url, method);
        rs->in_first_call = 0;
        return ret;
    }
    if (atomic_load_explicit(&rs->done, memory_order_acquire))
        return send_prepared(rs);
    if (*upload_size) {
        size_t n = *upload_size;
        *upload_size = 0;
        return body_take(rs, upload_data, n);
    }
    /* the request is in: no rate rule until the reply; a hang-up stops its work */
    conn_track_waiting(rs->track, rs->srv->cfg.cancel_on_hangup ? &rs->cancel : NULL);
    if (rs->deferred)
        return reply_send_deferred(rs);
    if (rs->over_budget)
        return send_error(rs, 503, "busy", "the server's memory budget cannot hold this request body now; retry",
                          "Retry-After", "2");
    if (rs->too_large) /* the whole body was read: the connection stays usable */
        return send_error(rs, 413, "body_too_large", "the request body is larger than the limit",
                          NULL, NULL);
    if (rs->work_started)
        return MHD_YES;
    switch (rs->kind) {
    case REQ_SIMULATE:
    case REQ_COMPARE:
    case REQ_CHARACTERIZE:
        return start_simulation(rs);
    case REQ_SWEEP:
        return start_sweep(rs);
    case REQ_JOB_RESULT: /* a job's result, with --redis */
        return start_remote_result(rs);
    case REQ_PLAIN:
        break;
    }
    return MHD_YES;
}
