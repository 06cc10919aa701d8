/*
 * pool.h - a fixed pool of worker threads fed by one bounded FIFO queue.
 *
 * Threads: `workers` threads, created by pool_create and joined by
 * pool_destroy.  Each takes the oldest queued item and runs item->work(item)
 * with no lock held.  Nothing else runs on them.
 *
 * Queue: a FIFO of at most `capacity` items waiting (running items do not
 * count).  pool_submit_batch enqueues n items all-or-nothing, so a request
 * that needs n workers (a comparison of n models) is either accepted whole
 * or refused at once with -EAGAIN; the caller answers 503 then.
 *
 * Lock rule: one mutex guards the queue, the counters and the state flags;
 * it is held only to link/unlink items and update counters, never while
 * `work` runs and never while calling out of this module.
 *
 * Ownership: the pool never allocates or frees items: the caller embeds a
 * pool_item in its own structure, keeps it alive until its `work` has
 * returned, and frees it there or later (the pool does not touch an item
 * after calling work).
 */
#ifndef MECANUM_POOL_H
#define MECANUM_POOL_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct pool pool;
typedef struct pool_item pool_item;

struct pool_item {
    void (*work)(pool_item *item);
    pool_item *next; /* private to the pool */
};

typedef struct pool_stats {
    size_t workers, capacity;
    size_t queued;  /* waiting */
    size_t busy;    /* running */
    unsigned long long completed, rejected;
} pool_stats;

/* Creates the pool. Returns 0, -EINVAL (workers or capacity 0), -ENOMEM, or
 * the negated pthread error; on failure *out is NULL and nothing is left. */
int pool_create(size_t workers, size_t capacity, pool **out);

/* Enqueues items[0..n-1] (their `work` set) in order, all or none.
 * Returns 0; -EAGAIN if fewer than n places are free (counted as rejected);
 * -EPIPE after pool_shutdown; -EINVAL if n is 0 or exceeds the capacity. */
int pool_submit_batch(pool *p, pool_item **items, size_t n);
int pool_submit(pool *p, pool_item *item);

/* Stops accepting work; queued items still run. Idempotent. */
void pool_shutdown(pool *p);

/* Waits until nothing is queued or running, or timeout_ms passes (< 0: no
 * limit). Returns 0 when idle, -ETIMEDOUT otherwise. */
int pool_wait_idle(pool *p, long timeout_ms);

void pool_get_stats(pool *p, pool_stats *st);

/* Shuts down, runs what is queued, joins the threads, frees. Accepts NULL. */
void pool_destroy(pool *p);

#ifdef __cplusplus
}
#endif
#endif
