/* warm_cache.c - see warm_cache.h. */
#include "warm_cache.h"

#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>

#include "base/lock_order.h"
#include "model/invariant.h"

#if defined(__SANITIZE_ADDRESS__)
#define WARM_USE_MALLOC 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define WARM_USE_MALLOC 1
#endif
#endif
#ifndef WARM_USE_MALLOC
#define WARM_USE_MALLOC 0
#endif

#define HUGE_PAGE ((size_t)2 << 20)
#define SMALL_GRAIN ((size_t)64 << 10)

/* An idle block's first bytes, while the cache holds it (bulk.c writes its
 * own header there when the block is lent). */
typedef struct idle_block {
    struct idle_block *next; /* newer first */
    size_t size;
} idle_block;

struct warm_cache {
    ms_mutex lock;
    bulk_source source;
    idle_block *idle;
    warm_cache_stats st;
    int closed; /* destroyed: returns are unmapped; the last frees the record */
};

static size_t block_size_for(size_t need)
{
    const size_t grain = need >= HUGE_PAGE ? HUGE_PAGE : SMALL_GRAIN;
    return (need + grain - 1) / grain * grain;
}

static void *map_block(size_t size)
{
#if WARM_USE_MALLOC
    return malloc(size);
#else
    if (size < HUGE_PAGE) {
        void *p = mmap(NULL, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        return p == MAP_FAILED ? NULL : p;
    }
    /* 2 MiB-aligned: map one huge page more, then trim both ends */
    char *raw = mmap(NULL, size + HUGE_PAGE, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw == MAP_FAILED)
        return NULL;
    char *p = (char *)(((uintptr_t)raw + HUGE_PAGE - 1) & ~(uintptr_t)(HUGE_PAGE - 1));
    if (p > raw)
        munmap(raw, (size_t)(p - raw));
    munmap(p + size, (size_t)(raw + size + HUGE_PAGE - (p + size)));
    (void)madvise(p, size, MADV_HUGEPAGE); /* a hint: refused where THP is off */
    return p;
#endif
}

static void unmap_block(void *p, size_t size)
{
#if WARM_USE_MALLOC
    (void)size;
    free(p);
#else
    munmap(p, size);
#endif
}

static void unmap_list(idle_block *b)
{
    while (b) {
        idle_block *next = b->next;
        unmap_block(b, b->size);
        b = next;
    }
}

/* Under the lock: the smallest idle block that fits `need` without wasting
 * more than need + 2 MiB, unlinked; NULL if none. */
static idle_block *take_fitting(warm_cache *c, size_t need)
{
    idle_block **best = NULL;
    for (idle_block **pp = &c->idle; *pp; pp = &(*pp)->next) {
        const size_t s = (*pp)->size;
        if (s >= need && s <= 2 * need + HUGE_PAGE && (!best || s < (*best)->size))
            best = pp;
    }
    if (!best)
        return NULL;
    idle_block *b = *best;
    *best = b->next;
    c->st.idle_bytes -= b->size;
    return b;
}

static void *cache_get(void *ctx, size_t need, size_t *size)
{
    warm_cache *c = ctx;
    ms_mutex_lock(&c->lock);
    idle_block *b = take_fitting(c, need);
    if (b) {
        c->st.hits++;
        c->st.lent_bytes += b->size;
        *size = b->size;
    } else {
        c->st.misses++;
    }
    ms_mutex_unlock(&c->lock);
    if (b)
        return b;
    const size_t fresh = block_size_for(need);
    void *p = map_block(fresh);
    if (!p)
        return NULL;
    ms_mutex_lock(&c->lock);
    c->st.lent_bytes += fresh;
    ms_mutex_unlock(&c->lock);
    *size = fresh;
    return p;
}

/* Under the lock: unlinks the oldest idle blocks until `room` more bytes
 * fit under the cap; returns them as a list to unmap. */
static idle_block *evict_for(warm_cache *c, size_t room)
{
    idle_block *out = NULL;
    while (c->idle && c->st.idle_bytes + room > c->st.cap) {
        idle_block **pp = &c->idle;
        while ((*pp)->next)
            pp = &(*pp)->next;
        idle_block *old = *pp;
        *pp = NULL;
        c->st.idle_bytes -= old->size;
        c->st.released_bytes += old->size;
        old->next = out;
        out = old;
    }
    return out;
}

static void cache_put(void *ctx, void *base, size_t size)
{
    warm_cache *c = ctx;
    idle_block *drop = NULL;
    int keep = 0, last = 0;
    ms_mutex_lock(&c->lock);
    MS_INVARIANT(c->st.lent_bytes >= size);
    c->st.lent_bytes -= size;
    if (!c->closed && size <= c->st.cap) {
        drop = evict_for(c, size);
        idle_block *b = base;
        *b = (idle_block){.next = c->idle, .size = size};
        c->idle = b;
        c->st.idle_bytes += size;
        keep = 1;
    } else {
        c->st.released_bytes += size;
        last = c->closed && c->st.lent_bytes == 0;
    }
    ms_mutex_unlock(&c->lock);
    unmap_list(drop);
    if (!keep)
        unmap_block(base, size);
    if (last) { /* the destroyed cache's last block is back */
        ms_mutex_destroy(&c->lock);
        free(c);
    }
}

warm_cache *warm_cache_create(size_t cap)
{
    warm_cache *c = calloc(1, sizeof *c);
    if (!c)
        return NULL;
    if (ms_mutex_init(&c->lock, LOCK_LEAF, "warm cache") != 0) {
        free(c);
        return NULL;
    }
    c->st.cap = cap;
    c->source = (bulk_source){.get = cache_get, .put = cache_put, .ctx = c};
    return c;
}

void warm_cache_set_cap(warm_cache *c, size_t cap)
{
    ms_mutex_lock(&c->lock);
    c->st.cap = cap;
    ms_mutex_unlock(&c->lock);
}

const bulk_source *warm_cache_source(warm_cache *c)
{
    return &c->source;
}

void warm_cache_add_stats(warm_cache *c, warm_cache_stats *st)
{
    ms_mutex_lock(&c->lock);
    st->cap += c->st.cap;
    st->idle_bytes += c->st.idle_bytes;
    st->lent_bytes += c->st.lent_bytes;
    st->hits += c->st.hits;
    st->misses += c->st.misses;
    st->released_bytes += c->st.released_bytes;
    ms_mutex_unlock(&c->lock);
}

void warm_cache_destroy(warm_cache *c)
{
    if (!c)
        return;
    ms_mutex_lock(&c->lock);
    idle_block *idle = c->idle;
    c->idle = NULL;
    c->st.idle_bytes = 0;
    c->closed = 1;
    const int none_lent = c->st.lent_bytes == 0;
    ms_mutex_unlock(&c->lock);
    unmap_list(idle);
    if (none_lent) {
        ms_mutex_destroy(&c->lock);
        free(c);
    }
}
