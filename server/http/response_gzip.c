/* response_gzip.c - see response_gzip.h. */
#include "response_gzip.h"
#include "model/bulk.h"

#include <stdlib.h>

#include "sched/budget.h"
#include "base/compress.h"

void response_gzip_wanted(request_state *rs)
{
    rs->varies_by_encoding = 1;
    rs->gzip_ok = rs->srv->cfg.api_gzip &&
                  accepts_gzip(MHD_lookup_connection_value(rs->conn, MHD_HEADER_KIND,
                                                           MHD_HTTP_HEADER_ACCEPT_ENCODING));
}

void response_gzip_apply(request_state *rs)
{
    api_response *resp = &rs->resp;
    const size_t n = resp->len;
    if (!rs->gzip_ok || !resp->body || n < GZIP_MIN_BYTES)
        return;
    budget *b = rs->srv->budget;
    const size_t peak = gzip_peak_bytes(n);
    if (budget_try_reserve(b, peak) != 0)
        return; /* no room for both buffers now: identity */
    char *z = NULL;
    size_t zlen = 0;
    if (gzip_compress(resp->body, n, GZIP_API_LEVEL, &z, &zlen) != 0 || zlen >= n) {
        bulk_free(z);
        budget_release(b, peak);
        return;
    }
    /* zlib's state is gone; hold only the bytes used (the large block goes
     * back to its cache, or to the system) */
    size_t held = gzip_out_bound(n);
    char *shrunk = bulk_realloc(z, zlen, zlen);
    if (shrunk) {
        z = shrunk;
        held = zlen;
    }
    bulk_free(resp->body);
    resp->body = z;
    resp->len = zlen;
    rs->gzipped = 1;
    budget_release(b, rs->reserved + peak - held); /* the identity body's and the rest of the peak */
    rs->reserved = held;
}

void response_gzip_headers(const request_state *rs, struct MHD_Response *r)
{
    if (rs->varies_by_encoding)
        MHD_add_response_header(r, MHD_HTTP_HEADER_VARY, "Accept-Encoding");
    if (rs->gzipped)
        MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_ENCODING, "gzip");
}
