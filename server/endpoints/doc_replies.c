/* doc_replies.c - see doc_replies.h. */
#include "doc_replies.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "base/compress.h"
#include "http/replies.h"
#include "model/bulk.h"

static const char *header(request_state *rs, const char *name)
{
    return MHD_lookup_connection_value(rs->conn, MHD_HEADER_KIND, name);
}

/* The reply's body: the identity bytes (taken) or a copy of the gzip form;
 * *len is the body's length.  NULL when out of memory. */
static char *reply_body(const cached_doc *d, int gzipped, char *plain, size_t *len)
{
    if (!gzipped)
        return plain;
    bulk_free(plain);
    char *copy = bulk_alloc(d->gz_len);
    if (copy) {
        memcpy(copy, d->gz, d->gz_len);
        *len = d->gz_len;
    }
    return copy;
}

enum MHD_Result serve_cached_doc(request_state *rs, cached_doc *d, outbuf *body, const char *type)
{
    size_t len = 0;
    char *plain = outbuf_steal(body, &len);
    if (!plain)
        return send_error(rs, 500, "internal", "out of memory", NULL, NULL);
    const unsigned long long hash = cached_doc_refresh(d, plain, len);
    const int gzipped = d->gz && accepts_gzip(header(rs, MHD_HTTP_HEADER_ACCEPT_ENCODING));
    char tag[40], gz_tag[40];
    snprintf(tag, sizeof tag, "\"%016llx\"", hash);
    snprintf(gz_tag, sizeof gz_tag, "\"%016llx-gz\"", hash);
    const char *inm = header(rs, MHD_HTTP_HEADER_IF_NONE_MATCH);
    const int status = inm && (etag_listed(inm, tag) || etag_listed(inm, gz_tag)) ? 304 : 200;
    const size_t len_of_200 = gzipped ? d->gz_len : len;
    struct MHD_Response *r;
    if (status == 304) {
        bulk_free(plain);
        r = reply_not_modified(len_of_200);
    } else {
        char *out = reply_body(d, gzipped, plain, &len);
        r = NULL;
        if (out && reply_create(rs, out, len, &r) == -EAGAIN) /* out is taken either way */
            return reply_busy(rs);
    }
    if (!r)
        return MHD_NO;
    reply_add_common_headers(rs->srv, r, status == 304 ? NULL : type);
    MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
    MHD_add_response_header(r, MHD_HTTP_HEADER_ETAG, gzipped ? gz_tag : tag);
    MHD_add_response_header(r, MHD_HTTP_HEADER_VARY, "Accept-Encoding");
    if (gzipped && status == 200)
        MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_ENCODING, "gzip");
    rs->status = status;
    rs->bytes = status == 304 ? 0 : len_of_200;
    return reply_queue(rs, (unsigned)status, r);
}
