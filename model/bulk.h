/*
 * bulk.h - where the big arrays come from: a trajectory's series, the
 * solver's sampled states, a reply's buffer.  Not physics: the one seam
 * through which a caller (the server's workers) can serve these from warm
 * memory instead of fresh pages (server/sched/warm_cache.h).
 *
 * A thread with no source set (the CLI, the tests, any non-worker thread)
 * gets plain malloc; so does every request below BULK_MIN_CACHED bytes.
 * A thread that set a source gets its blocks from it.  Every block starts
 * with a header naming where it came from, so bulk_free may be called on
 * any thread, long after the allocating thread moved on: a reply freed by
 * libmicrohttpd's thread goes back to the worker's cache that lent it.
 *
 * Rule: memory from bulk_alloc is released with bulk_free, never free();
 * bulk_free accepts NULL.  Checked builds verify the header (MS_INVARIANT).
 *
 * Thread safety: bulk_set_source affects the calling thread only; a
 * source's put must accept blocks from any thread (it locks).
 */
#ifndef MECANUM_BULK_H
#define MECANUM_BULK_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Requests smaller than this always come from malloc. */
#define BULK_MIN_CACHED (256u * 1024u)

/* What a block of a source is: `size` bytes at `base`, the first
 * BULK_HEADER_BYTES of which are bulk.c's header. */
#define BULK_HEADER_BYTES 64u

typedef struct bulk_source {
    /* A block of at least `need` bytes (header included); its true size in
     * *size.  NULL when out of memory. */
    void *(*get)(void *ctx, size_t need, size_t *size);
    /* Takes back a block from get, from any thread. */
    void (*put)(void *ctx, void *base, size_t size);
    void *ctx;
} bulk_source;

/* The calling thread's source from now on; NULL: malloc. */
void bulk_set_source(const bulk_source *s);

/* n bytes (uninitialised), or NULL when out of memory. */
void *bulk_alloc(size_t n);

/* p (from bulk_alloc, or NULL) grown or shrunk to n bytes, the first
 * `keep` of them preserved (keep <= n and <= p's size); NULL when out of
 * memory, and then p is unchanged.  A malloc'd block that stays below
 * BULK_MIN_CACHED is realloc'd in place. */
void *bulk_realloc(void *p, size_t n, size_t keep);

/* Releases p (from bulk_alloc) on any thread; accepts NULL. */
void bulk_free(void *p);

#ifdef __cplusplus
}
#endif
#endif
