/*
 * pool.h - a fixed pool of worker threads fed by a fair, cost-aware queue.
 *
 * Threads: `workers` threads, created by pool_create and joined by
 * pool_destroy.  Each runs item->work(item) with no lock held.  Nothing
 * else runs on them, except that a worker about to start a batch may wait
 * for its cost to fit the budget (below).
 *
 * Order: work arrives in batches (pool_submit_fair; a comparison of n
 * models is one batch of n items).  Batches wait in a fair queue
 * (fair_queue.h: deficit round robin between clients, weighted by cost);
 * a started batch's items go to a FIFO of ready items that workers drain
 * before they start another batch, so a batch's models run side by side.
 * A running item may pause at pool_yield for another client's (below).
 *
 * Admission by cost: with a budget attached (pool_attach_budget), a batch
 * starts only once its cost is reserved from the budget.  One worker at a
 * time waits for that (the others keep running ready items), at most until
 * the batch's deadline; then the batch starts anyway with nothing reserved
 * (item->reserved 0) so its work can answer "could not start in time".
 * The pool never releases: the caller releases the bytes reserved for it
 * (the sum of its items' `reserved`) when the memory is gone.
 *
 * Bounds: at most `capacity` items wait (queued or ready, all clients), at
 * most `client_cap` batches per client (pool_set_client_cap); a batch
 * costing more than the whole budget is refused at once.
 *
 * Clock: CLOCK_MONOTONIC everywhere (clock.h), deadlines included.
 *
 * Lock rule: one mutex guards the queues, the counters and the state flags;
 * it is held only to link/unlink items and update counters, never while
 * `work` runs, never while waiting on the budget and never while calling
 * out of this module, but for one budget_try_reserve (which never waits)
 * in pool_yield: so the pool's lock has rank LOCK_POOL, below the budget's
 * leaf (base/lock_order.h), and no lock of ours may be held while calling
 * the pool but the Redis request lock and the live sessions' lock
 * (endpoints/live_session.h), ranked lower still.
 *
 * Warm memory: each worker's big blocks (model/bulk.h) come from a warm
 * cache of its own (warm_cache.h), created with the pool and installed as
 * the worker thread's bulk source; pool_set_warm_cache sets their cap.
 *
 * Ownership: the caller embeds a pool_item in its own structure, keeps it
 * alive until its `work` has returned, and frees it there or later (the
 * pool does not touch an item after calling work).  The pool allocates one
 * small record per batch and frees it when the batch's last item returns.
 */
#ifndef MECANUM_POOL_H
#define MECANUM_POOL_H

#include <stddef.h>

#include "budget.h"
#include "warm_cache.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct pool pool;
typedef struct pool_item pool_item;

struct pool_item {
    void (*work)(pool_item *item);
    size_t reserved; /* set before work: bytes reserved for this item's batch
                      * (all on its first item; 0 if none or timed out) */
    pool_item *next; /* private to the pool */
    void *batch;     /* private to the pool */
};

typedef struct pool_batch_opts {
    const char *client; /* fairness key (copied, FQ_KEY_MAX chars); NULL: "" */
    size_t cost;        /* bytes to reserve from the budget before starting */
    double deadline;    /* clock_mono_s() time after which the batch should
                         * not wait for the budget any more; 0: none */
    const char *id;     /* the request's own id for pool_request_place (copied,
                         * FQ_ID_MAX chars, see fair_queue.h); NULL: none */
} pool_batch_opts;

typedef struct pool_stats {
    size_t workers, capacity;
    size_t queued;          /* items waiting (not started) */
    size_t waiting_batches; /* batches not started */
    size_t busy;            /* items running */
    unsigned long long completed; /* items */
    unsigned long long rejected;  /* batches refused */
    unsigned long long preemptions; /* items run in place of a paused one (pool_yield) */
    double batches_per_s;   /* recent drain rate while busy; 0: unknown */
    double cost_per_s;      /* the same in cost (bytes of budget) */
} pool_stats;

/* Creates the pool. Returns 0, -EINVAL (workers or capacity 0), -ENOMEM, or
 * the negated pthread error; on failure *out is NULL and nothing is left. */
int pool_create(size_t workers, size_t capacity, pool **out);

/* Attach before the first submit; the budget must outlive the pool. */
void pool_attach_budget(pool *p, budget *b);
/* The attached budget (NULL: none), for submitters that release what
 * their items were reserved.  Takes the pool's lock: call it with none of
 * the caller's held. */
budget *pool_budget(pool *p);

/* Most batches one client may have waiting (0: no cap, the default). */
void pool_set_client_cap(pool *p, size_t batches);

/*
 * Enqueues the batch items[0..n-1] (their `work` set), all or none.
 * Returns 0; -EAGAIN if fewer than n places are free; -EDQUOT if the client
 * has client_cap batches waiting; -E2BIG if cost exceeds the budget's
 * limit (the three counted as rejected); -EPIPE after pool_shutdown;
 * -EINVAL if n is 0 or exceeds the capacity; -ENOMEM.
 */
int pool_submit_fair(pool *p, const pool_batch_opts *o, pool_item **items, size_t n);

/* The same with client "", cost 0, no deadline. */
int pool_submit_batch(pool *p, pool_item **items, size_t n);
int pool_submit(pool *p, pool_item *item);

/*
 * Seconds a new batch from `client` is expected to wait before it starts:
 * while every worker is busy, the time until one is expected to be free
 * (from how long the running items have run, and the items of started
 * batches still to run, at the mean item time), plus the
 * batches fair order serves first (fq_entries_ahead) over the recent drain
 * rate in batches per busy second (none while no rate has been measured).
 * 0 when a worker is free and nothing waits.  with_running 0 leaves the
 * running work out: what its remaining time is, is a guess (an item about
 * to return that ran long counts as long again), good for a client's
 * expectation and Retry-After, not for refusing a request.
 */
double pool_estimate_wait(pool *p, const char *client, int with_running);

/*
 * Where the waiting batch of `client` with `id` stands: returns 1 and sets
 * *ahead to the batches fair order starts before it (fq_place, plus the one
 * a worker is starting, if any) and *wait_s to (*ahead + 1) over the drain
 * rate (each start waits for a batch to finish; 0 while no rate is
 * measured).  The batch being started itself has *ahead 0.  Returns 0 when
 * no such batch waits (running, done or unknown).
 */
int pool_request_place(pool *p, const char *client, const char *id, size_t *ahead, double *wait_s);

/*
 * Takes back a batch that has not started: if the batch submitted for
 * `client` whose first item is `first` still waits in the fair queue, it
 * leaves it, none of its items will run, and the pool forgets it (nothing
 * was reserved for it); returns 1.  Returns 0 when no such batch waits: it
 * started (or a worker is reserving its cost), is done, or never came.
 * Compares `first` with the waiting batches' first items only, so it may
 * be called with an item whose batch is done.  The caller answers the
 * request itself.
 */
int pool_withdraw(pool *p, const char *client, const pool_item *first);

/*
 * Replaces a batch that has not started by another, in its place: if the
 * batch of o->client whose first item is `old_first` still waits in the
 * fair queue, items[0..n-1] (the new batch, with o's cost, deadline and
 * id) take its place there (fq_replace: served when it would have been),
 * and the old batch's items will never run; returns 1.  Returns 0 when no
 * such batch waits (nothing changed; see pool_withdraw), or with nothing
 * changed -EPIPE (shut down), -E2BIG (o->cost over the budget's limit),
 * -EAGAIN (no room for the larger batch), -EINVAL, -ENOMEM.  The client's
 * cap is not checked: the number of its batches does not change.
 */
int pool_replace_waiting(pool *p, const pool_item *old_first, const pool_batch_opts *o, pool_item **items, size_t n);

/*
 * The preemption point: a running item's work may call this between steps
 * (the solver's yield hook, model/simulate.h), with no lock held, on the
 * worker running it; on any other thread it does nothing.  When no worker
 * is free, work of another client waits, and the item's client runs on two
 * or more workers (or on the only one), the item pauses here and this
 * worker runs one item of another client in its place, to the end: the
 * first item of a started batch, else the next batch in fair order among
 * the other clients if its cost fits the budget now.  An item run in
 * place does not yield again.  So one client's running work cannot hold
 * every worker for longer than the gap between two calls while another
 * client waits.  ctx is the pool (void * for the hook's type).
 */
void pool_yield(void *ctx);

/* 0 turns pool_yield into a no-op (1, preempting, is the default).  Any time. */
void pool_set_preempt(pool *p, int on);

/* Stops accepting work; queued items still run. Idempotent. */
void pool_shutdown(pool *p);

/* Waits until nothing is queued or running, or timeout_ms passes (< 0: no
 * limit). Returns 0 when idle, -ETIMEDOUT otherwise. */
int pool_wait_idle(pool *p, long timeout_ms);

void pool_get_stats(pool *p, pool_stats *st);

/* Each worker keeps up to cap_per_worker bytes of its big blocks warm
 * between requests (warm_cache.h); 0, the default, keeps none.  Any time. */
void pool_set_warm_cache(pool *p, size_t cap_per_worker);

/* The workers' warm caches, summed. */
void pool_warm_stats(pool *p, warm_cache_stats *st);

/* Shuts down, runs what is queued, joins the threads, frees. Accepts NULL. */
void pool_destroy(pool *p);

#ifdef __cplusplus
}
#endif
#endif
