/*
 * warm_cache.h - a worker's warm memory: the big blocks its requests
 * allocate (series, solver states, reply buffers: model/bulk.h) kept
 * mapped between requests instead of unmapped at free and faulted in
 * again by the next request.  Touching a fresh 4 KiB page costs about
 * 9 us on the virtual machines teaching labs run on (bench/README.md,
 * "Warm memory"): a 50001-sample reply paid more for its page faults than
 * for its numbers.
 *
 * Design: one cache per pool worker (sched/pool.c creates them and each
 * worker installs its own as its thread's bulk source).  A block is taken
 * from the cache by the worker that needs it (best fit, never more than
 * twice the size asked plus 2 MiB, so a small request does not take a big
 * block) and comes back from whichever thread frees it: a reply returns
 * from libmicrohttpd's thread when its last byte is sent.  A block still
 * being sent to a slow reader is simply not in the cache, so one slow
 * reader cannot pin a worker's cache, and a block is never reused while
 * it is read.
 *
 * Bounds: at most `cap` bytes (virtual size) are kept idle per cache; a
 * block that would go over evicts the least recently returned ones, and a
 * block larger than the cap goes back to the OS (munmap).  The memory
 * budget (budget.h) still counts every request's reservation as before:
 * the cache only keeps memory no request holds.  cap 0 keeps nothing.
 *
 * Pages: blocks of 2 MiB or more are mapped 2 MiB-aligned with
 * madvise(MADV_HUGEPAGE), so where transparent huge pages are enabled
 * (`madvise` or `always`) a first touch maps 2 MiB at once.  Under
 * AddressSanitizer blocks come from malloc instead, so that ASan still
 * sees every overrun; the caching is the same.
 *
 * Threads and lock: any thread may return a block; a cache's ms_mutex (a
 * leaf in server/README.md's lock order) guards its lists and counters and
 * is never held while mapping or unmapping.
 *
 * Ownership: warm_cache_destroy frees the idle blocks at once; a block
 * still lent out is unmapped when it comes back, and the cache's own
 * record is freed with the last one, so a reply that outlives the pool is
 * never a use after free.
 */
#ifndef MECANUM_WARM_CACHE_H
#define MECANUM_WARM_CACHE_H

#include <stddef.h>

#include "model/bulk.h"

typedef struct warm_cache warm_cache;

typedef struct warm_cache_stats {
    size_t cap;          /* bytes it may keep idle */
    size_t idle_bytes;   /* kept, ready for the next request */
    size_t lent_bytes;   /* taken by requests or still being sent */
    unsigned long long hits, misses; /* blocks served warm / mapped fresh */
    unsigned long long released_bytes; /* given back to the OS over the cap */
} warm_cache_stats;

/* NULL when out of memory. */
warm_cache *warm_cache_create(size_t cap);

/* Changes the cap; blocks over it go at their next return. */
void warm_cache_set_cap(warm_cache *c, size_t cap);

/* The cache as a bulk source (model/bulk.h), for bulk_set_source on the
 * thread that owns it.  Valid until warm_cache_destroy. */
const bulk_source *warm_cache_source(warm_cache *c);

/* Adds c's figures to *st (st->cap too). */
void warm_cache_add_stats(warm_cache *c, warm_cache_stats *st);

/* See "Ownership" above.  Accepts NULL. */
void warm_cache_destroy(warm_cache *c);

#endif
