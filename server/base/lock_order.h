/*
 * lock_order.h - the server's mutexes, each with its place in the one lock
 * order of server/README.md ("Lock order"), and a check that makes that
 * order true: a thread may take a lock only while every lock it already
 * holds has a lower rank.
 *
 * Checked builds (MECANUM_CHECKED=1: the tests, Debug and sanitizer builds)
 * keep, per thread, the locks it holds, and abort with both locks' names
 * when a lock is taken out of order (an inversion that could deadlock, even
 * if this run did not) or released by a thread that does not hold it -- the
 * way SQLite's assert(sqlite3_mutex_held(...)) states its rules in code.
 * Release builds (MECANUM_CHECKED=0) compile to the plain pthread calls.
 *
 * Ranks: a lower rank is taken first.  Two locks of the same rank are
 * never held together, so LOCK_LEAF, the rank of almost every lock, means
 * "nothing else is taken while this is held".  A new lock takes LOCK_LEAF
 * unless it must nest; then it gets a rank here and a line in
 * server/README.md.  Locks outside server/ (api/json_parse.c's cJSON lock,
 * libmicrohttpd's, hiredis has none) are not ours to rank: none of ours is
 * held while calling into them, except the JSON lock, which is a leaf that
 * no server lock is held around.
 *
 * Thread safety: as pthread mutexes; the bookkeeping is thread-local.
 * Condition waits must go through ms_cond_wait / ms_cond_timedwait, which
 * keep the record (the lock is held again when they return).
 */
#ifndef MECANUM_LOCK_ORDER_H
#define MECANUM_LOCK_ORDER_H

#ifndef MECANUM_CHECKED
#define MECANUM_CHECKED 0
#endif

#include <pthread.h>
#include <time.h>

typedef enum lock_rank {
    LOCK_REDIS_REQUEST = 1, /* jobs/redis: serialises the request connection; nests the resolver's */
    LOCK_REDIS_RESOLVER = 2, /* jobs/redis/client/redis_resolve.c: the resolver's answer */
    LOCK_LIVE = 3,           /* endpoints/live_session.c: live sessions; nests the pool's (withdraw, submit) */
    LOCK_POOL = 4,           /* sched/pool.c: the queues; pool_yield nests a budget try-reserve */
    LOCK_LEAF = 9,           /* every other lock */
} lock_rank;

typedef struct ms_mutex {
    pthread_mutex_t m;
    lock_rank rank;
    const char *name; /* for the abort message */
} ms_mutex;

#define MS_MUTEX_INITIALIZER(rank, name) {PTHREAD_MUTEX_INITIALIZER, (rank), (name)}

/* 0, or pthread_mutex_init's error (then nothing is left to destroy). */
int ms_mutex_init(ms_mutex *mu, lock_rank rank, const char *name);
void ms_mutex_destroy(ms_mutex *mu);

#if MECANUM_CHECKED
/* Checked builds: the order check, then the pthread call (lock_order.c). */
void ms_mutex_lock(ms_mutex *mu);
void ms_mutex_unlock(ms_mutex *mu);
int ms_cond_wait(pthread_cond_t *c, ms_mutex *mu);
int ms_cond_timedwait(pthread_cond_t *c, ms_mutex *mu, const struct timespec *until);
/* 1 if the calling thread holds mu. */
int ms_mutex_held(const ms_mutex *mu);
#else
/* (pthread_mutex_lock fails only on misuse, which checked builds catch.) */
static inline void ms_mutex_lock(ms_mutex *mu)
{
    (void)pthread_mutex_lock(&mu->m);
}
static inline void ms_mutex_unlock(ms_mutex *mu)
{
    (void)pthread_mutex_unlock(&mu->m);
}
static inline int ms_cond_wait(pthread_cond_t *c, ms_mutex *mu)
{
    return pthread_cond_wait(c, &mu->m);
}
static inline int ms_cond_timedwait(pthread_cond_t *c, ms_mutex *mu, const struct timespec *until)
{
    return pthread_cond_timedwait(c, &mu->m, until);
}
/* Unknown without the bookkeeping: 1, so asserts on it hold. */
static inline int ms_mutex_held(const ms_mutex *mu)
{
    (void)mu;
    return 1;
}
#endif

#endif
