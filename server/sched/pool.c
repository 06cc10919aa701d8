/* pool.c - see pool.h for the threads, the order, the lock rule and ownership. */
#include "pool.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "base/clock.h"
#include "base/lock_order.h"
#include "base/thread_name.h"
#include "fair_queue.h"
#include "model/invariant.h"

/* Most a worker waits on the budget in one go, to notice shutdown. */
#define BUDGET_SLICE_MS 200
/* The drain rate forgets half of what it saw every this many busy seconds. */
#define RATE_HALF_LIFE_S 5.0

typedef struct batch {
    fq_entry e; /* first: the fair queue hands us this pointer */
    pool_item *first;
    size_t n, left; /* items; items not yet returned */
    double deadline;
    char client[FQ_KEY_MAX + 1];
} batch;

/* The worker running on this thread, for pool_yield; depth 1 while it runs
 * an item in pool_yield (that item does not yield again). */
static _Thread_local struct {
    pool *p;
    size_t slot;
    int depth;
} this_worker;

struct pool {
    ms_mutex lock;
    pthread_cond_t has_work; /* an item became ready, a batch queued, a reservation ended, shutdown */
    pthread_cond_t idle;     /* broadcast when queued + busy reaches 0 */
    fair_queue *fq;          /* batches not started */
    pool_item *ready, *ready_tail; /* items of started batches */
    budget *budget;
    size_t client_cap;
    size_t queued, busy, capacity, nthreads, capacity_threads;
    int reserving; /* a worker is waiting on the budget */
    batch *starting; /* the batch it waits for (popped, not ready), or NULL */
    char starting_client[FQ_KEY_MAX + 1];
    unsigned long long completed, rejected;
    /* drain rate: decayed sums of finished batches, their cost, busy seconds */
    double done_batches, done_cost, busy_s, busy_since;
    /* running work: when each worker's item started (0: idle), and the
     * decayed sums of finished items and their seconds on a worker */
    double *started_at;
    batch **slot_batch;  /* the batch of the item each worker runs on top (NULL: idle) */
    atomic_size_t queued_hint; /* `queued`, read by pool_yield without the lock */
    atomic_int preempt;        /* pool_set_preempt */
    unsigned long long preemptions;
    size_t next_slot;
    double done_items, done_item_s;
    atomic_int stopping;
    pthread_t *threads;
    warm_cache **caches;     /* one per worker (warm_cache.h) */
    atomic_size_t started;   /* workers that took their cache */
};

/* Lock held: counts busy time for the drain rate. */
static void account_busy(pool *p, double now)
{
    if (p->busy > 0)
        p->busy_s += now - p->busy_since;
    p->busy_since = now;
    if (p->busy_s > 2 * RATE_HALF_LIFE_S) {
        p->busy_s /= 2;
        p->done_batches /= 2;
        p->done_cost /= 2;
        p->done_items /= 2;
        p->done_item_s /= 2;
    }
}

/* Lock held: the item worker `slot` ran returned; finishes its batch's
 * accounting. */
static void item_returned(pool *p, batch *b, size_t slot)
{
    const double now = clock_mono_s();
    account_busy(p, now);
    p->done_items += 1;
    p->done_item_s += now - p->started_at[slot];
    p->started_at[slot] = 0;
    p->busy--;
    p->completed++;
    if (--b->left == 0) {
        p->done_batches += 1;
        p->done_cost += (double)b->e.cost;
        free(b);
    }
    if (p->busy == 0 && p->queued == 0)
        pthread_cond_broadcast(&p->idle);
}

/* Lock held on entry and exit; released while waiting on the budget.
 * Starts the next batch in fair order: reserves its cost, makes it ready. */
static void start_batch(pool *p)
{
    batch *b = (batch *)fq_pop(p->fq, p->starting_client);
    size_t got = 0;
    if (p->budget && b->e.cost > 0) {
        p->reserving = 1;
        p->starting = b;
        ms_mutex_unlock(&p->lock);
        for (;;) {
            long ms = BUDGET_SLICE_MS;
            if (b->deadline > 0)
                ms = (long)fmin(ms, fmax(0, (b->deadline - clock_mono_s()) * 1e3));
            if (budget_reserve(p->budget, b->e.cost, ms) == 0) {
                got = b->e.cost;
                break;
            }
            if ((b->deadline > 0 && clock_mono_s() >= b->deadline) || atomic_load(&p->stopping))
                break; /* starts unreserved: its work answers "could not start in time" */
        }
        ms_mutex_lock(&p->lock);
        p->reserving = 0;
        p->starting = NULL;
    }
    b->first->reserved = got;
    pool_item *last = b->first;
    while (last->next)
        last = last->next;
    if (p->ready_tail)
        p->ready_tail->next = b->first;
    else
        p->ready = b->first;
    p->ready_tail = last;
    pthread_cond_broadcast(&p->has_work);
}

static void *worker_main(void *arg)
{
    thread_name_set("mecanum-worker");
    pool *p = arg;
    const size_t me = atomic_fetch_add(&p->started, 1);
    MS_INVARIANT(me < p->capacity_threads);
    bulk_set_source(warm_cache_source(p->caches[me])); /* this thread's big blocks stay warm */
    ms_mutex_lock(&p->lock);
    const size_t slot = p->next_slot++;
    this_worker.p = p;
    this_worker.slot = slot;
    for (;;) {
        while (!p->ready && (fq_length(p->fq) == 0 || p->reserving) && !atomic_load(&p->stopping))
            ms_cond_wait(&p->has_work, &p->lock);
        if (!p->ready && fq_length(p->fq) > 0 && !p->reserving) {
            start_batch(p);
            continue;
        }
        if (!p->ready) {
            if (fq_length(p->fq) == 0 && !p->reserving)
                break; /* stopping and drained */
            ms_cond_wait(&p->has_work, &p->lock); /* another worker is reserving */
            continue;
        }
        pool_item *it = p->ready;
        p->ready = it->next;
        if (!p->ready)
            p->ready_tail = NULL;
        batch *b = it->batch;
        MS_INVARIANT(p->queued > 0);
        atomic_store_explicit(&p->queued_hint, --p->queued, memory_order_relaxed);
        const double now = clock_mono_s();
        account_busy(p, now);
        p->started_at[slot] = now;
        p->slot_batch[slot] = b;
        p->busy++;
        ms_mutex_unlock(&p->lock);

        it->work(it); /* no lock held; `it` may be freed by now */

        ms_mutex_lock(&p->lock);
        p->slot_batch[slot] = NULL;
        item_returned(p, b, slot);
    }
    ms_mutex_unlock(&p->lock);
    return NULL;
}

/* One warm cache per worker, keeping nothing until pool_set_warm_cache.
 * 0 or -ENOMEM (caches_destroy frees what was made). */
static int caches_create(pool *p)
{
    p->caches = calloc(p->capacity_threads, sizeof *p->caches);
    if (!p->caches)
        return -ENOMEM;
    for (size_t i = 0; i < p->capacity_threads; i++)
        if (!(p->caches[i] = warm_cache_create(0)))
            return -ENOMEM;
    return 0;
}

/* After the workers are joined: a block still lent (a reply being sent)
 * frees itself when it comes back (warm_cache.h). */
static void caches_destroy(pool *p)
{
    for (size_t i = 0; p->caches && i < p->capacity_threads; i++)
        warm_cache_destroy(p->caches[i]);
    free(p->caches);
    p->caches = NULL;
}

/* The pool's lock and condition variables: 0, or a pthread error with
 * none of them left initialised. */
static int sync_init(pool *p)
{
    int rc = ms_mutex_init(&p->lock, LOCK_POOL, "pool");
    if (rc != 0)
        return rc;
    rc = pthread_cond_init(&p->has_work, NULL);
    if (rc == 0) {
        rc = clock_cond_init(&p->idle); /* pool_wait_idle's timeout is monotonic */
        if (rc == 0)
            return 0;
        pthread_cond_destroy(&p->has_work);
    }
    ms_mutex_destroy(&p->lock);
    return rc;
}

int pool_create(size_t workers, size_t capacity, pool **out)
{
    *out = NULL;
    if (workers == 0 || capacity == 0)
        return -EINVAL;
    pool *p = calloc(1, sizeof *p);
    if (!p)
        return -ENOMEM;
    p->threads = calloc(workers, sizeof *p->threads);
    p->started_at = calloc(workers, sizeof *p->started_at);
    p->slot_batch = calloc(workers, sizeof *p->slot_batch);
    p->fq = fq_create((size_t)256 << 10); /* 256 KiB per turn: about one light request */
    p->capacity_threads = workers;
    int rc = p->threads && p->started_at && p->slot_batch && p->fq && caches_create(p) == 0 ? sync_init(p) : ENOMEM;
    if (rc != 0) {
        caches_destroy(p);
        fq_destroy(p->fq);
        free(p->slot_batch);
        free(p->started_at);
        free(p->threads);
        free(p);
        return -rc;
    }
    p->capacity = capacity;
    p->busy_since = clock_mono_s();
    atomic_store(&p->preempt, 1);
    for (size_t i = 0; i < workers; i++) {
        rc = pthread_create(&p->threads[i], NULL, worker_main, p);
        if (rc != 0) {
            p->nthreads = i;
            pool_destroy(p);
            return -rc;
        }
    }
    p->nthreads = workers;
    *out = p;
    return 0;
}

void pool_attach_budget(pool *p, budget *b)
{
    ms_mutex_lock(&p->lock);
    p->budget = b;
    ms_mutex_unlock(&p->lock);
}

budget *pool_budget(pool *p)
{
    ms_mutex_lock(&p->lock);
    budget *b = p->budget;
    ms_mutex_unlock(&p->lock);
    return b;
}

void pool_set_client_cap(pool *p, size_t batches)
{
    ms_mutex_lock(&p->lock);
    p->client_cap = batches;
    ms_mutex_unlock(&p->lock);
}

/* Lock held: why the batch cannot be queued now, or 0. */
static int refusal(pool *p, const pool_batch_opts *o, size_t n)
{
    if (atomic_load(&p->stopping))
        return -EPIPE;
    if (p->budget && !budget_could_fit(p->budget, o->cost))
        return -E2BIG;
    if (p->capacity - p->queued < n)
        return -EAGAIN;
    if (p->client_cap) {
        size_t waiting, cost;
        fq_client_load(p->fq, o->client, &waiting, &cost);
        if (waiting >= p->client_cap)
            return -EDQUOT;
    }
    return 0;
}

/* A batch record for items[0..n-1], linked; NULL when out of memory. */
static batch *batch_new(const pool_batch_opts *o, pool_item **items, size_t n)
{
    batch *b = malloc(sizeof *b);
    if (!b)
        return NULL;
    *b = (batch){.e.cost = o->cost, .first = items[0], .n = n, .left = n, .deadline = o->deadline};
    snprintf(b->client, sizeof b->client, "%s", o->client ? o->client : "");
    if (o->id)
        snprintf(b->e.id, sizeof b->e.id, "%s", o->id);
    for (size_t i = 0; i < n; i++) {
        items[i]->next = i + 1 < n ? items[i + 1] : NULL;
        items[i]->batch = b;
        items[i]->reserved = 0;
    }
    return b;
}

int pool_submit_fair(pool *p, const pool_batch_opts *o, pool_item **items, size_t n)
{
    if (n == 0 || n > p->capacity)
        return -EINVAL;
    batch *b = batch_new(o, items, n);
    if (!b)
        return -ENOMEM;
    ms_mutex_lock(&p->lock);
    int rc = refusal(p, o, n);
    if (rc == 0)
        rc = fq_push(p->fq, o->client, &b->e);
    if (rc == 0) {
        p->queued += n;
        atomic_store_explicit(&p->queued_hint, p->queued, memory_order_relaxed);
        pthread_cond_signal(&p->has_work);
    } else if (rc != -EPIPE && rc != -ENOMEM) {
        p->rejected++;
    }
    ms_mutex_unlock(&p->lock);
    if (rc != 0)
        free(b);
    return rc;
}

int pool_submit_batch(pool *p, pool_item **items, size_t n)
{
    const pool_batch_opts o = {0};
    return pool_submit_fair(p, &o, items, n);
}

int pool_submit(pool *p, pool_item *item)
{
    return pool_submit_batch(p, &item, 1);
}

/* Lock held: seconds until a worker is free for a new batch: until the
 * first busy worker frees (0 if one is idle), then the items of started
 * batches still ready (a compare's other models) at the mean item time
 * over the workers.  An item that has run e seconds has max(mean - e, e)
 * left: what the mean says, but past half the mean as long again as it has
 * run (work that has run long tends to run long; with no item timed, e). */
static double first_free_s(const pool *p, double now)
{
    const double mean = p->done_items > 0 ? p->done_item_s / p->done_items : 0;
    double first = -1;
    for (size_t i = 0; p->busy >= p->nthreads && i < p->nthreads; i++) {
        if (p->started_at[i] <= 0)
            continue;
        const double e = now - p->started_at[i], left = mean - e > e ? mean - e : e;
        if (first < 0 || left < first)
            first = left;
    }
    size_t ready = 0; /* items of started batches that no worker has yet */
    for (const pool_item *it = p->ready; it; it = it->next)
        ready++;
    return (first > 0 ? first : 0) + (double)ready * mean / (double)p->nthreads;
}

double pool_estimate_wait(pool *p, const char *client, int with_running)
{
    ms_mutex_lock(&p->lock);
    double rate = p->busy_s > 0 ? p->done_batches / p->busy_s : 0;
    double ahead = (double)fq_entries_ahead(p->fq, client);
    int idle = p->busy < p->nthreads && fq_length(p->fq) == 0 && !p->ready;
    const double first = idle || !with_running ? 0 : first_free_s(p, clock_mono_s());
    ms_mutex_unlock(&p->lock);
    return idle ? 0 : first + (rate > 0 ? ahead / rate : 0);
}

int pool_request_place(pool *p, const char *client, const char *id, size_t *ahead, double *wait_s)
{
    char key[FQ_KEY_MAX + 1];
    snprintf(key, sizeof key, "%s", client ? client : "");
    ms_mutex_lock(&p->lock);
    const double rate = p->busy_s > 0 ? p->done_batches / p->busy_s : 0;
    long place = fq_place(p->fq, key, id);
    const int starting = p->starting != NULL;
    if (place < 0 && starting && id && strcmp(p->starting->e.id, id) == 0 && strcmp(p->starting_client, key) == 0)
        place = 0; /* popped, waiting for its memory: next to start */
    else if (place >= 0 && starting)
        place++;
    ms_mutex_unlock(&p->lock);
    if (place < 0)
        return 0;
    *ahead = (size_t)place;
    *wait_s = rate > 0 ? ((double)place + 1) / rate : 0;
    return 1;
}

static int batch_starts_with(const fq_entry *e, const void *first)
{
    return ((const batch *)e)->first == first;
}

int pool_withdraw(pool *p, const char *client, const pool_item *first)
{
    ms_mutex_lock(&p->lock);
    batch *b = (batch *)fq_remove(p->fq, client, batch_starts_with, first);
    if (b) {
        MS_INVARIANT(p->queued >= b->n);
        p->queued -= b->n;
        atomic_store_explicit(&p->queued_hint, p->queued, memory_order_relaxed);
        if (p->busy == 0 && p->queued == 0)
            pthread_cond_broadcast(&p->idle);
    }
    ms_mutex_unlock(&p->lock);
    const int taken = b != NULL;
    free(b);
    return taken;
}

int pool_replace_waiting(pool *p, const pool_item *old_first, const pool_batch_opts *o, pool_item **items, size_t n)
{
    if (n == 0 || n > p->capacity)
        return -EINVAL;
    batch *b = batch_new(o, items, n);
    if (!b)
        return -ENOMEM;
    ms_mutex_lock(&p->lock);
    batch *old = NULL;
    int rc = atomic_load(&p->stopping) ? -EPIPE : p->budget && !budget_could_fit(p->budget, o->cost) ? -E2BIG : 0;
    if (rc == 0) {
        old = (batch *)fq_replace(p->fq, b->client, batch_starts_with, old_first, &b->e);
        if (old && p->capacity - p->queued + old->n < n) { /* undo: no room for the larger batch */
            fq_replace(p->fq, b->client, batch_starts_with, items[0], &old->e);
            rc = -EAGAIN;
        } else if (old) {
            p->queued = p->queued - old->n + n;
            atomic_store_explicit(&p->queued_hint, p->queued, memory_order_relaxed);
            rc = 1;
        }
    }
    ms_mutex_unlock(&p->lock);
    free(rc == 1 ? (void *)old : (void *)b);
    return rc;
}

/* ---- preemption (pool_yield) ---- */

/* Lock held: 1 if the client of `mine` holds more than its share while
 * others wait: no worker is free, and it runs on two or more of them (or
 * on the only one). */
static int holds_too_many(const pool *p, const batch *mine)
{
    size_t running = 0, its = 0;
    for (size_t i = 0; i < p->nthreads; i++) {
        const batch *b = p->slot_batch[i];
        running += b != NULL;
        its += b && strcmp(b->client, mine->client) == 0;
    }
    return running == p->nthreads && (its >= 2 || p->nthreads == 1);
}

/* Lock held: the first ready item of a client other than `client`, taken
 * off the ready FIFO; NULL if none. */
static pool_item *take_ready_other(pool *p, const char *client)
{
    pool_item **link = &p->ready, *prev = NULL;
    for (pool_item *it = p->ready; it; prev = it, link = &it->next, it = it->next) {
        if (strcmp(((batch *)it->batch)->client, client) == 0)
            continue;
        *link = it->next;
        if (p->ready_tail == it)
            p->ready_tail = prev;
        it->next = NULL;
        return it;
    }
    return NULL;
}

/* Lock held: starts the next batch in fair order of a client other than
 * `client` if its cost fits the budget now (no waiting: the caller holds a
 * worker), and returns its first item, its others made ready; NULL if
 * none, or it does not fit (then it goes back where it was). */
static pool_item *start_other(pool *p, const char *client)
{
    if (p->reserving)
        return NULL; /* a worker is starting a batch: fair order is its to keep */
    batch *b = (batch *)fq_pop_except(p->fq, client, NULL);
    if (!b)
        return NULL;
    const size_t cost = p->budget ? b->e.cost : 0;
    if (cost > 0 && budget_try_reserve(p->budget, cost) != 0) {
        const int back = fq_push_front(p->fq, b->client, &b->e);
        MS_INVARIANT(back == 0); /* right after its pop: cannot fail (fair_queue.h) */
        return NULL;
    }
    pool_item *it = b->first;
    it->reserved = cost;
    pool_item *rest = it->next, *last = rest;
    it->next = NULL;
    if (rest) {
        while (last->next)
            last = last->next;
        if (p->ready_tail)
            p->ready_tail->next = rest;
        else
            p->ready = rest;
        p->ready_tail = last;
        pthread_cond_broadcast(&p->has_work);
    }
    return it;
}

/* Lock held on entry and exit, released while `it` runs: runs another
 * client's item on this worker, in place of the paused item of `mine`. */
static void run_in_place(pool *p, pool_item *it, batch *mine)
{
    const size_t slot = this_worker.slot;
    batch *b = it->batch;
    atomic_store_explicit(&p->queued_hint, --p->queued, memory_order_relaxed);
    p->preemptions++;
    const double paused_since = clock_mono_s(), started = p->started_at[slot];
    account_busy(p, paused_since);
    p->started_at[slot] = paused_since;
    p->slot_batch[slot] = b; /* `busy` counts workers: this one was busy already */
    this_worker.depth = 1;
    ms_mutex_unlock(&p->lock);

    it->work(it); /* no lock held; `it` may be freed by now */

    ms_mutex_lock(&p->lock);
    this_worker.depth = 0;
    item_returned(p, b, slot);
    p->busy++; /* item_returned counted this worker off: it goes back to the paused item */
    p->slot_batch[slot] = mine;
    p->started_at[slot] = started + (clock_mono_s() - paused_since); /* its own time, not the pause */
}

void pool_yield(void *ctx)
{
    pool *p = ctx;
    if (this_worker.p != p || this_worker.depth > 0 || !atomic_load_explicit(&p->preempt, memory_order_relaxed) ||
        atomic_load_explicit(&p->queued_hint, memory_order_relaxed) == 0)
        return; /* not a worker of p, already in place of another, off, or nothing waits */
    ms_mutex_lock(&p->lock);
    batch *mine = p->slot_batch[this_worker.slot];
    pool_item *it = NULL;
    if (mine && !atomic_load(&p->stopping) && holds_too_many(p, mine)) {
        it = take_ready_other(p, mine->client);
        if (!it)
            it = start_other(p, mine->client);
    }
    if (it)
        run_in_place(p, it, mine);
    ms_mutex_unlock(&p->lock);
}

void pool_set_preempt(pool *p, int on)
{
    atomic_store(&p->preempt, on != 0);
}

void pool_shutdown(pool *p)
{
    ms_mutex_lock(&p->lock);
    atomic_store(&p->stopping, 1);
    pthread_cond_broadcast(&p->has_work);
    ms_mutex_unlock(&p->lock);
}

int pool_wait_idle(pool *p, long timeout_ms)
{
    struct timespec until;
    clock_deadline_after_ms(&until, timeout_ms < 0 ? 0 : timeout_ms);
    int rc = 0;
    ms_mutex_lock(&p->lock);
    while (p->queued + p->busy > 0) {
        if (timeout_ms < 0) {
            ms_cond_wait(&p->idle, &p->lock);
        } else if (ms_cond_timedwait(&p->idle, &p->lock, &until) == ETIMEDOUT) {
            rc = p->queued + p->busy > 0 ? -ETIMEDOUT : 0;
            break;
        }
    }
    ms_mutex_unlock(&p->lock);
    return rc;
}

void pool_get_stats(pool *p, pool_stats *st)
{
    ms_mutex_lock(&p->lock);
    account_busy(p, clock_mono_s());
    st->workers = p->nthreads;
    st->capacity = p->capacity;
    st->queued = p->queued;
    st->waiting_batches = fq_length(p->fq);
    st->busy = p->busy;
    st->completed = p->completed;
    st->rejected = p->rejected;
    st->preemptions = p->preemptions;
    st->batches_per_s = p->busy_s > 0 ? p->done_batches / p->busy_s : 0;
    st->cost_per_s = p->busy_s > 0 ? p->done_cost / p->busy_s : 0;
    ms_mutex_unlock(&p->lock);
}

void pool_destroy(pool *p)
{
    if (!p)
        return;
    pool_shutdown(p);
    for (size_t i = 0; i < p->nthreads; i++)
        pthread_join(p->threads[i], NULL);
    pthread_cond_destroy(&p->idle);
    pthread_cond_destroy(&p->has_work);
    ms_mutex_destroy(&p->lock);
    fq_destroy(p->fq);
    caches_destroy(p);
    free(p->slot_batch);
    free(p->started_at);
    free(p->threads);
    free(p);
}

void pool_set_warm_cache(pool *p, size_t cap_per_worker)
{
    for (size_t i = 0; i < p->capacity_threads; i++)
        warm_cache_set_cap(p->caches[i], cap_per_worker);
}

void pool_warm_stats(pool *p, warm_cache_stats *st)
{
    *st = (warm_cache_stats){0};
    for (size_t i = 0; i < p->capacity_threads; i++)
        warm_cache_add_stats(p->caches[i], st);
}
