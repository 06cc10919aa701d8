/* bulk.c - see bulk.h. */
#include "bulk.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "invariant.h"

#define BULK_MAGIC 0x6d6563616e756d62ull /* "mecanumb" */

typedef struct bulk_header {
    uint64_t magic;
    size_t size;               /* the whole block, header included */
    const bulk_source *source; /* NULL: malloc'd */
} bulk_header;
_Static_assert(sizeof(bulk_header) <= BULK_HEADER_BYTES, "the header fits its room");

static _Thread_local const bulk_source *thread_source;

void bulk_set_source(const bulk_source *s)
{
    thread_source = s;
}

void *bulk_alloc(size_t n)
{
    if (n > SIZE_MAX - BULK_HEADER_BYTES)
        return NULL;
    const size_t need = n + BULK_HEADER_BYTES;
    const bulk_source *s = n >= BULK_MIN_CACHED ? thread_source : NULL;
    size_t size = need;
    bulk_header *h = s ? s->get(s->ctx, need, &size) : malloc(need);
    if (!h)
        return NULL;
    MS_INVARIANT(size >= need);
    *h = (bulk_header){.magic = BULK_MAGIC, .size = size, .source = s};
    return (char *)h + BULK_HEADER_BYTES;
}

static bulk_header *header_of(void *p)
{
    return (bulk_header *)(void *)((char *)p - BULK_HEADER_BYTES); /* the header starts the block */
}

void *bulk_realloc(void *p, size_t n, size_t keep)
{
    if (!p)
        return bulk_alloc(n);
    bulk_header *h = header_of(p);
    MS_INVARIANT(h->magic == BULK_MAGIC && keep <= n && keep + BULK_HEADER_BYTES <= h->size);
    if (!h->source && n < BULK_MIN_CACHED) { /* small and malloc'd: let malloc grow it */
        bulk_header *g = realloc(h, n + BULK_HEADER_BYTES);
        if (!g)
            return NULL;
        g->size = n + BULK_HEADER_BYTES;
        return (char *)g + BULK_HEADER_BYTES;
    }
    void *q = bulk_alloc(n);
    if (q) {
        memcpy(q, p, keep);
        bulk_free(p);
    }
    return q;
}

void bulk_free(void *p)
{
    if (!p)
        return;
    bulk_header *h = header_of(p);
    if (h->magic != BULK_MAGIC) { /* not from bulk_alloc, or freed twice: leak it, never corrupt */
        MS_INVARIANT(h->magic == BULK_MAGIC);
        return;
    }
    h->magic = 0; /* a second bulk_free of p fails the check */
    if (h->source)
        h->source->put(h->source->ctx, h, h->size);
    else
        free(h);
}
