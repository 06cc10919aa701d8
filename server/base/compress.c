/* compress.c - see compress.h. */
#include "compress.h"
#include "model/bulk.h"

#include <ctype.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <stdint.h>
#include <strings.h>
#include <zlib.h>

/* The q-value after a coding's name: 1 when absent; 0 only for q=0(.000). */
static int q_nonzero(const char *p, const char *end)
{
    const char *q = p;
    while (q < end && (q = memchr(q, ';', (size_t)(end - q)))) {
        q++;
        while (q < end && isspace((unsigned char)*q))
            q++;
        if (q + 1 < end && (*q == 'q' || *q == 'Q') && q[1] == '=')
            return strtod(q + 2, NULL) > 0;
    }
    return 1;
}

int accepts_gzip(const char *ae)
{
    if (!ae)
        return 0;
    for (const char *p = ae; *p;) {
        while (*p == ' ' || *p == '\t' || *p == ',')
            p++;
        const char *end = strchr(p, ',');
        if (!end)
            end = p + strlen(p);
        size_t name = strcspn(p, " \t;,");
        if (((name == 4 && strncasecmp(p, "gzip", 4) == 0) || (name == 1 && *p == '*')) && q_nonzero(p, end))
            return 1;
        p = end;
    }
    return 0;
}

int gzip_compress(const void *in, size_t n, int level, char **out, size_t *out_len)
{
    if (n > (size_t)UINT32_MAX) /* zlib's avail_in is 32 bits */
        return -EIO;
    z_stream z;
    memset(&z, 0, sizeof z);
    if (deflateInit2(&z, level, Z_DEFLATED, 15 + 16 /* gzip wrapper */, 8, Z_DEFAULT_STRATEGY) != Z_OK)
        return -EIO;
    const size_t cap = gzip_out_bound(n);
    /* zlib's counters are 32 bits; and gzip_out_bound's promise: a zlib
     * that breaks it is refused rather than overrun */
    if (cap > (size_t)UINT32_MAX || deflateBound(&z, (uLong)n) > cap) {
        deflateEnd(&z);
        return -EIO;
    }
    char *buf = bulk_alloc(cap);
    if (!buf) {
        deflateEnd(&z);
        return -ENOMEM;
    }
    z.next_in = (Bytef *)in;
    z.avail_in = (uInt)n;
    z.next_out = (Bytef *)buf;
    z.avail_out = (uInt)cap;
    int rc = deflate(&z, Z_FINISH); /* deflateBound guarantees one call suffices */
    size_t len = z.total_out;
    deflateEnd(&z);
    if (rc != Z_STREAM_END) {
        bulk_free(buf);
        return -EIO;
    }
    *out = buf;
    *out_len = len;
    return 0;
}

/* zlib's wrapper is 6 bytes, gzip's 18 (a header of 10, a trailer of 8). */
#define GZIP_WRAPPER_EXTRA (18 - 6)
/* deflate's state at windowBits 15, memLevel 8 (zlib.h), and the stream. */
#define DEFLATE_STATE_BYTES (((size_t)1 << 17) + ((size_t)1 << 17) + 8192)

size_t gzip_out_bound(size_t n)
{
    return (size_t)compressBound((uLong)n) + GZIP_WRAPPER_EXTRA;
}

size_t gzip_peak_bytes(size_t n)
{
    return gzip_out_bound(n) + DEFLATE_STATE_BYTES;
}
