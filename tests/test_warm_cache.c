/*
 * The warm cache (server/sched/warm_cache.h) behind bulk memory
 * (model/bulk.h): a freed block is reused by the next request of its
 * worker, small requests never take big blocks, a block freed on another
 * thread (a reply sent by libmicrohttpd's thread) returns to the cache
 * that lent it, a block still lent (a reply being sent) is not reused,
 * the cap holds with eviction of the oldest, big blocks are 2 MiB aligned
 * for huge pages, and a destroyed cache frees its last block when that
 * comes back.  Meant to run under ASan and TSan too.
 */
#include <pthread.h>
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "sanitizer.h"
#include "model/bulk.h"
#include "sched/warm_cache.h"

#define MIB ((size_t)1 << 20)


static warm_cache_stats stats(warm_cache *c)
{
    warm_cache_stats st = {0};
    warm_cache_add_stats(c, &st);
    return st;
}

static void reuse_and_fit(void)
{
    warm_cache *c = warm_cache_create(64 * MIB);
    bulk_set_source(warm_cache_source(c));
    char *a = bulk_alloc(10 * MIB);
    CHECK(a != NULL);
    memset(a, 1, 10 * MIB);
    bulk_free(a);
    CHECK(stats(c).idle_bytes >= 10 * MIB);
    char *b = bulk_alloc(9 * MIB); /* fits the idle block: the same memory, warm */
    CHECK(b == a);
    CHECK(stats(c).hits == 1 && stats(c).misses == 1);
    char *small = bulk_alloc(300 << 10); /* must not take the 10 MiB block (it is lent anyway) */
    bulk_free(b);
    char *small2 = bulk_alloc(300 << 10);
    CHECK(small2 != b); /* 10 MiB > 2 x 300 KiB + 2 MiB: left for a big request */
    char *tiny = bulk_alloc(1000); /* below BULK_MIN_CACHED: malloc, not counted */
    const warm_cache_stats st = stats(c);
    CHECK(st.hits + st.misses == 4);
    bulk_free(tiny);
    bulk_free(small);
    bulk_free(small2);
    bulk_set_source(NULL);
    warm_cache_destroy(c);
}

typedef struct handoff {
    char *block;
} handoff;

static void *free_elsewhere(void *arg)
{
    handoff *h = arg;
    bulk_free(h->block); /* as libmicrohttpd's thread frees a sent reply */
    return NULL;
}

static void cross_thread_and_in_flight(void)
{
    warm_cache *c = warm_cache_create(64 * MIB);
    bulk_set_source(warm_cache_source(c));
    handoff h = {bulk_alloc(8 * MIB)}; /* a reply still being sent */
    CHECK(h.block != NULL);
    CHECK(stats(c).lent_bytes >= 8 * MIB && stats(c).idle_bytes == 0);
    char *other = bulk_alloc(8 * MIB); /* the worker serves another request meanwhile */
    CHECK(other != NULL && other != h.block);
    bulk_free(other);
    char *again = bulk_alloc(8 * MIB);
    CHECK(again == other && again != h.block); /* the block in flight is never handed out */
    pthread_t t;
    pthread_create(&t, NULL, free_elsewhere, &h);
    pthread_join(t, NULL);
    const warm_cache_stats st = stats(c);
    CHECK(st.idle_bytes >= 8 * MIB); /* back in the cache that lent it */
    CHECK(st.lent_bytes >= 8 * MIB && st.lent_bytes < 16 * MIB); /* only `again` */
    bulk_free(again);
    CHECK(stats(c).lent_bytes == 0);
    bulk_set_source(NULL);
    warm_cache_destroy(c);
}

static void cap_and_eviction(void)
{
    warm_cache *c = warm_cache_create(6 * MIB);
    bulk_set_source(warm_cache_source(c));
    char *big = bulk_alloc(8 * MIB); /* over the cap: back to the OS when freed */
    bulk_free(big);
    warm_cache_stats st = stats(c);
    CHECK(st.idle_bytes == 0 && st.released_bytes >= 8 * MIB);
    char *p[3];
    for (int i = 0; i < 3; i++)
        p[i] = bulk_alloc(2 * MIB); /* 2 MiB + header: a 4 MiB block each */
    for (int i = 0; i < 3; i++)
        bulk_free(p[i]);
    st = stats(c);
    CHECK(st.idle_bytes <= st.cap); /* the oldest went to make room */
    CHECK(st.idle_bytes > 0);
    char *q = bulk_alloc(2 * MIB);
    CHECK(q == p[2]); /* the newest stayed */
    bulk_free(q);
    warm_cache_set_cap(c, 0);
    char *r = bulk_alloc(2 * MIB);
    bulk_free(r); /* cap 0: nothing more is kept */
    CHECK(stats(c).idle_bytes <= 4 * MIB);
    bulk_set_source(NULL);
    warm_cache_destroy(c);
}

static void alignment(void)
{
#if !TEST_UNDER_ASAN /* blocks come from malloc then (warm_cache.c) */
    warm_cache *c = warm_cache_create(64 * MIB);
    bulk_set_source(warm_cache_source(c));
    char *a = bulk_alloc(5 * MIB);
    CHECK(((uintptr_t)(a - BULK_HEADER_BYTES) & (2 * MIB - 1)) == 0); /* the block starts a huge page */
    bulk_free(a);
    bulk_set_source(NULL);
    warm_cache_destroy(c);
#endif
}

static void destroyed_with_a_block_out(void)
{
    warm_cache *c = warm_cache_create(64 * MIB);
    bulk_set_source(warm_cache_source(c));
    char *reply = bulk_alloc(4 * MIB);
    char *idle = bulk_alloc(4 * MIB);
    bulk_free(idle);
    bulk_set_source(NULL);
    warm_cache_destroy(c); /* the idle block goes now; `reply` is still being sent */
    memset(reply, 2, 4 * MIB);
    bulk_free(reply); /* frees the block and the cache's record: LeakSanitizer checks */
}

static void no_source_is_malloc(void)
{
    char *a = bulk_alloc(1 * MIB);
    CHECK(a != NULL);
    a = bulk_realloc(a, 2 * MIB, 1 * MIB);
    CHECK(a != NULL);
    char *s = bulk_alloc(100);
    memcpy(s, "warm", 5);
    s = bulk_realloc(s, 200, 5);
    CHECK(s && strcmp(s, "warm") == 0);
    bulk_free(s);
    bulk_free(a);
    bulk_free(NULL);
}

int main(void)
{
    reuse_and_fit();
    cross_thread_and_in_flight();
    cap_and_eviction();
    alignment();
    destroyed_with_a_block_out();
    no_source_is_malloc();
    return check_summary("test_warm_cache");
}
