/* get_endpoints.c - see get_endpoints.h. */
#include "queue_status.h"
#include "get_endpoints.h"
#include "live_session.h"

#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

#include "api/catalog.h"
#include "base/compress.h"
#include "model/bulk.h"
#include "doc_replies.h"
#include "openapi_doc.h"
#include "process_metrics.h"
#include "http/replies.h"

static const char *header(request_state *rs, const char *name)
{
    return MHD_lookup_connection_value(rs->conn, MHD_HEADER_KIND, name);
}

/* Conditional (304), gzip'd or plain: the rules are in static_files.h. */
enum MHD_Result serve_static(request_state *rs, const char *url)
{
    server *s = rs->srv;
    static_file f;
    if (!s->has_root || static_open(&s->root, url, &f) != 0)
        return send_error(rs, 404, "not_found", "no such file", NULL, NULL);
    int versioned = MHD_lookup_connection_value(rs->conn, MHD_GET_ARGUMENT_KIND, "v") != NULL;
    int status = static_not_modified(&f, header(rs, MHD_HTTP_HEADER_IF_NONE_MATCH),
                                     header(rs, MHD_HTTP_HEADER_IF_MODIFIED_SINCE)) ? 304 : 200;
    const static_gz *gz = NULL;
    const int gzip = f.compressible && accepts_gzip(header(rs, MHD_HTTP_HEADER_ACCEPT_ENCODING));
    if (status == 200 && gzip)
        gz = static_gzip(&f); /* NULL: not cached, send it plain */
    struct MHD_Response *r = NULL;
    if (status == 304) {
        close(f.fd);
        size_t len_of_200 = (size_t)f.size;
        size_t gz_len;
        if (gzip && static_gzip_size(&f, &gz_len) == 0)
            len_of_200 = gz_len;
        r = reply_not_modified(len_of_200);
    } else {
        (void)reply_file_response(rs, f.fd, (size_t)f.size, gz, &r); /* r stays NULL on failure */
    }
    if (!r)
        return MHD_NO;
    reply_add_common_headers(s, r, status == 304 ? NULL : f.content_type);
    MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, static_cache_control(&f, versioned));
    MHD_add_response_header(r, MHD_HTTP_HEADER_ETAG, f.etag);
    if (f.last_modified[0])
        MHD_add_response_header(r, MHD_HTTP_HEADER_LAST_MODIFIED, f.last_modified);
    if (f.compressible)
        MHD_add_response_header(r, MHD_HTTP_HEADER_VARY, "Accept-Encoding");
    if (gz)
        MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_ENCODING, "gzip");
    rs->status = status;
    rs->bytes = status == 304 ? 0 : gz ? gz->len : (size_t)f.size;
    return reply_queue(rs, (unsigned)status, r);
}

/* Numbers in their shortest form (dtoa.h): --deadline 0.3 is 0.3. */
static void write_limits(outbuf *b, const server_config *c)
{
    outbuf_printf(b, "{\"max_body\":%zu,\"max_samples\":%zu,\"max_t_end\":", c->max_body, c->limits.max_samples);
    outbuf_double(b, c->limits.max_t_end, 0);
    outbuf_printf(b, ",\"max_knots\":%zu,\"max_steps\":%ld,\"deadline_s\":", c->limits.max_knots, c->limits.max_steps);
    outbuf_double(b, c->limits.deadline_s, 0);
    outbuf_printf(b,
                  ",\"workers\":%u,\"sweep_sync_points\":%zu,\"max_sweep_points\":%zu,\"max_sweeps\":%u,"
                  "\"max_jobs\":%u,\"job_ttl_s\":",
                  c->workers, c->sweep_sync_points, c->max_sweep_points, c->max_sweeps, c->max_jobs);
    outbuf_double(b, c->job_ttl_s, 0);
    outbuf_puts(b, ",\"job_deadline_s\":");
    outbuf_double(b, c->job_deadline_s, 0);
    outbuf_puts(b, "}");
}

enum MHD_Result serve_get(request_state *rs, metrics_endpoint ep)
{
    server *s = rs->srv;
    outbuf b;
    outbuf_init(&b, 0);
    switch (ep) {
    case EP_MODELS:
        api_write_models(&b);
        return send_buf(rs, 200, "application/json", &b, NULL, NULL);
    case EP_PRESETS: /* read from the folder each time: a teacher may add a file */
        api_write_presets(&b, s->cfg.presets_dir, &s->cfg.limits, s->cfg.quiet ? NULL : stderr);
        return serve_cached_doc(rs, &s->presets_doc, &b, "application/json");
    case EP_OPENAPI:
        outbuf_append(&b, openapi_json, openapi_json_len);
        return serve_cached_doc(rs, &s->openapi_doc, &b, "application/json");
    case EP_HEALTHZ:
        outbuf_puts(&b, "{\"status\":\"ok\"}");
        return send_buf(rs, 200, "application/json", &b, NULL, NULL);
    case EP_READYZ:
        if (atomic_load(&s->shutting_down)) {
            outbuf_free(&b);
            return send_error(rs, 503, "shutting_down", "the server is shutting down", "Retry-After", "5");
        }
        outbuf_puts(&b, "{\"status\":\"ready\"}");
        return send_buf(rs, 200, "application/json", &b, NULL, NULL);
    case EP_LIMITS:
        write_limits(&b, &s->cfg);
        return send_buf(rs, 200, "application/json", &b, NULL, NULL);
    case EP_QUEUE: {
        const char *id = MHD_lookup_connection_value(rs->conn, MHD_GET_ARGUMENT_KIND, "id");
        if (id && !queue_id_valid(id)) {
            outbuf_free(&b);
            api_error e;
            api_error_set(&e, 400, "invalid_value", "id", "id must be 1 to %d characters of A-Z, a-z, 0-9, _ and -",
                          QUEUE_ID_MAX);
            return send_api_error(rs, &e);
        }
        queue_status_write_json(&b, s->workers, rs->client.text, id);
        return send_buf(rs, 200, "application/json", &b, NULL, NULL);
    }
    case EP_METRICS: {
        pool_stats st;
        pool_get_stats(s->workers, &st);
        metrics_write(&b, st.queued, st.busy, st.workers);
        queue_metrics_write(&b, s->workers, s->budget);
        upload_share_stats us;
        upload_share_get_stats(s->uploads, &us);
        metrics_write_uploads(&b, &us);
        metrics_write_preemptions(&b, st.preemptions);
        live_metrics_write(&b, s->live);
        size_t active, kept;
        sweep_jobs_counts(s->sweeps, &active, &kept);
        metrics_write_sweeps(&b, active, kept);
        job_store_write_metrics(&s->jobs, &b);
        metrics_write_connections(&b, conn_guard_open(s->guard));
        warm_cache_stats warm;
        pool_warm_stats(s->workers, &warm);
        metrics_write_warm_cache(&b, &warm);
        process_metrics_write(&b);
        return send_buf(rs, 200, "text/plain; version=0.0.4; charset=utf-8", &b, NULL, NULL);
    }
    default:
        outbuf_free(&b);
        return send_error(rs, 404, "not_found", "no such endpoint", NULL, NULL);
    }
}
