/* cached_doc.c - see cached_doc.h. */
#include "cached_doc.h"

#include "base/compress.h"
#include "model/bulk.h"

static uint64_t fnv1a64(const char *p, size_t n)
{
    uint64_t h = 0xcbf29ce484222325u;
    for (size_t i = 0; i < n; i++)
        h = (h ^ (unsigned char)p[i]) * 0x100000001b3u;
    return h;
}

uint64_t cached_doc_refresh(cached_doc *d, const char *body, size_t len)
{
    const uint64_t hash = fnv1a64(body, len);
    if (d->valid && d->hash == hash)
        return hash;
    cached_doc_free(d);
    if (len >= GZIP_MIN_BYTES && gzip_compress(body, len, GZIP_API_LEVEL, &d->gz, &d->gz_len) == 0 &&
        d->gz_len >= len) {
        bulk_free(d->gz); /* did not pay */
        d->gz = NULL;
    }
    d->hash = hash;
    d->valid = 1; /* also when gzip failed: the identity form is served */
    return hash;
}

void cached_doc_free(cached_doc *d)
{
    bulk_free(d->gz);
    *d = (cached_doc){0};
}
